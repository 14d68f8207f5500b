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
  # Whole episodes, as in the PPO recipe: the reward pays for holding, not for arriving once.
  env_kwargs: {terminate_on_success: false}
SkyGrip-Align-v0:
  total_timesteps: 300000
  obs_frame: heading
  # Four envs in subprocesses, one gradient step per four transitions: a gradient step per
  # transition ran at 30 env steps/s here (the Hover run), a 100k-step run took an hour.
  n_envs: 4
  learning_starts: 10000
  env_kwargs: {terminate_on_success: false}
SkyGrip-Approach-v0:
  # 400k steps (seed 0, 117 min here): 0%, every report episode a crash; the training evaluations
  # were 0% throughout, the episodes lengthening from 38 to 233 of 1000 steps. Too few steps.
  total_timesteps: 400000
  obs_frame: heading
  n_envs: 4
  learning_starts: 10000
  fine_features: true
  # clearance_reward: 2.0 (a soft barrier on the plate's clearance) was tried with PPO and
  # made it worse: 3 seeds 40 +- 45% success, 34% contacts (without it: 81 +- 13%, 18%).
  # Without facing_reward, PPO held with the body and plate turned 10-75 deg from the flower
  # (the expert: within 6 deg), which brings a plate corner into it; approach_reward: the
  # distance term is flat beyond ~1 m (as the PPO recipe).
  # closing_reward: the same closing barrier as the PPO recipe (the dense reward is the same for
  # every algorithm).
  env_kwargs: {terminate_on_success: false, facing_reward: 1.0, approach_reward: 1.0, closing_reward: 20.0}
