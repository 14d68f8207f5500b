history:
- start_spread: 0.2
  timesteps: 0
- start_spread: 0.4
  success_rate: 0.7
  timesteps: 183392
- start_spread: 0.6
  success_rate: 0.825
  timesteps: 227736
- start_spread: 0.8
  success_rate: 0.725
  timesteps: 266488
- start_spread: 1.0
  success_rate: 0.675
  timesteps: 325440
start_spread: 1.0
