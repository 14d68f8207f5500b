batch_size: 512
clip_range: 0.2
ent_coef: 0.0
env_kwargs:
  approach_reward: 1.0
  closing_reward: 20
  facing_reward: 1.0
  terminate_on_success: false
fine_features: true
gae_lambda: 0.95
gamma: 0.99
learning_rate: 0.0003
n_envs: 8
n_epochs: 10
n_steps: 256
normalize: true
obs_frame: heading
policy: MlpPolicy
policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), log_std_init=-1.0)
total_timesteps: 600000
