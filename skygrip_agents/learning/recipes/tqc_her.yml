# TQC + HER on goal observations (skygrip-train --algo tqc --recipe tqc_her).
default:
  policy: MultiInputPolicy
  her: true
  n_envs: 1
  total_timesteps: 500000
  normalize: false
  learning_rate: 7.3e-4
  buffer_size: 1000000
  batch_size: 512
  learning_starts: 5000
  gamma: 0.98
  tau: 0.02
  train_freq: 8
  gradient_steps: 8
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2)"
  env_kwargs: {obs_mode: goal}
SkyGrip-Hover-v0:
  total_timesteps: 100000
  # four envs, one gradient step per four transitions (as the off-policy Align recipes)
  n_envs: 4
  train_freq: 1
  gradient_steps: 1
  learning_starts: 10000
  # whole episodes (as the other Hover recipes); HER recomputes the dense reward from the goals
  env_kwargs: {obs_mode: goal, terminate_on_success: false}
