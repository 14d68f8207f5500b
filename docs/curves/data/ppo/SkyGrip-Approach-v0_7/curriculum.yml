history:
- start_spread: 0.2
  timesteps: 0
- start_spread: 0.4
  success_rate: 0.6
  timesteps: 367184
- start_spread: 0.6
  success_rate: 0.7
  timesteps: 509872
- start_spread: 0.8
  success_rate: 0.65
  timesteps: 544896
- start_spread: 1.0
  success_rate: 0.65
  timesteps: 581912
start_spread: 1.0
