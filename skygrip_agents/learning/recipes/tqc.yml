# TQC (sb3-contrib) hyperparameters keyed by env id. With env_kwargs obs_mode=goal, `her: true` adds HER.
default:
  policy: MlpPolicy
  n_envs: 1
  total_timesteps: 500000
  normalize: false
  learning_rate: 7.3e-4
  buffer_size: 1000000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.98
  tau: 0.02
  train_freq: 8
  gradient_steps: 8
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2, log_std_init=-3)"
SkyGrip-Hover-v0:
  total_timesteps: 100000
  env_kwargs: {terminate_on_success: false}
SkyGrip-Align-v0:
  total_timesteps: 300000
  obs_frame: heading
  # as SAC's Align recipe: 16 batched envs, one gradient step per four transitions
  n_envs: 16
  train_freq: 1
  gradient_steps: 4
  learning_starts: 10000
  env_kwargs: {terminate_on_success: false}
