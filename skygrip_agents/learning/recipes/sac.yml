# SAC hyperparameters keyed by env id. With env_kwargs obs_mode=goal, `her: true` adds HER.
default:
  policy: MlpPolicy
  n_envs: 1
  total_timesteps: 1000000
  normalize: false
  learning_rate: 3.0e-4
  buffer_size: 1000000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.98
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[256, 256, 256])"
SkyGrip-Hover-v0:
  total_timesteps: 100000
  # whole episodes, as in the PPO recipe
  env_kwargs: {terminate_on_success: false}
SkyGrip-Align-v0:
  total_timesteps: 300000
  obs_frame: heading
  # one gradient step per four transitions (one per transition ran at 30 env steps/s): 16 batched
  # envs and 4 gradient steps per vector step, so the physics steps 16 envs at once between updates
  n_envs: 16
  gradient_steps: 4
  learning_starts: 10000
  env_kwargs: {terminate_on_success: false}
SkyGrip-Approach-v0:
  total_timesteps: 400000
  obs_frame: heading
  n_envs: 16
  gradient_steps: 4
  learning_starts: 10000
  fine_features: true
  # the same dense reward as the PPO recipe
  env_kwargs: {terminate_on_success: false, facing_reward: 1.0, approach_reward: 1.0, closing_reward: 20.0}
