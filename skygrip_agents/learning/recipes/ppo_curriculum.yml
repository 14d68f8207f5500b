# PPO on Approach with a start-spread curriculum (skygrip_agents.learning.StartSpreadCurriculum): ppo.yml's
# SkyGrip-Approach-v0 section plus `curriculum`; evaluation always scores the full task.
# skygrip-train --algo ppo --env SkyGrip-Approach-v0 --recipe ppo_curriculum
default:
  policy: MlpPolicy
  n_envs: 8
  total_timesteps: 2000000
  normalize: true
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), log_std_init=-1.0)"
SkyGrip-Approach-v0:
  total_timesteps: 800000
  select_checkpoint: {episodes: 100, seed: 7000}
  obs_frame: heading
  fine_features: true
  env_kwargs: {terminate_on_success: false, facing_reward: 1.0, approach_reward: 1.0, closing_reward: 20.0}
  # start at 0.5-1.1 m; widen by 0.2 each time 60% of 40 episodes at the current spread succeed
  curriculum: {start: 0.2, step: 0.2, success: 0.6, episodes: 40}
