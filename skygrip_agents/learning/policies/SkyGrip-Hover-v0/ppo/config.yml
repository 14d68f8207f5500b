batch_size: 512
clip_range: 0.2
ent_coef: 0.0
env_kwargs:
  terminate_on_success: false
gae_lambda: 0.95
gamma: 0.99
learning_rate: 0.0003
n_envs: 8
n_epochs: 10
n_steps: 256
normalize: true
policy: MlpPolicy
policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), log_std_init=-1.0)
total_timesteps: 400000
