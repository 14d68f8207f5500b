batch_size: 512
buffer_size: 1000000
env_kwargs:
  obs_mode: goal
  terminate_on_success: false
gamma: 0.98
gradient_steps: 1
her: true
learning_rate: 0.00073
learning_starts: 10000
n_envs: 4
normalize: false
policy: MultiInputPolicy
policy_kwargs: dict(net_arch=[256, 256], n_critics=2)
tau: 0.02
total_timesteps: 100000
train_freq: 1
