# TD3 hyperparameters keyed by env id. With env_kwargs obs_mode=goal, --her adds HER.
default:
  policy: MlpPolicy
  n_envs: 1
  total_timesteps: 1000000
  normalize: false
  learning_rate: 1.0e-3
  buffer_size: 1000000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.98
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[256, 256, 256])"
