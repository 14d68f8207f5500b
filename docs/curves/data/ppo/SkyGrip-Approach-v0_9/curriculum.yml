history:
- start_spread: 0.2
  timesteps: 0
- start_spread: 0.4
  success_rate: 0.65
  timesteps: 146440
- start_spread: 0.6
  success_rate: 0.825
  timesteps: 191520
- start_spread: 0.8
  success_rate: 0.65
  timesteps: 227464
- start_spread: 1.0
  success_rate: 0.825
  timesteps: 295808
start_spread: 1.0
