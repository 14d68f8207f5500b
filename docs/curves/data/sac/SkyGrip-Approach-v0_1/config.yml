batch_size: 256
buffer_size: 1000000
env_kwargs:
  approach_reward: 1.0
  closing_reward: 20.0
  facing_reward: 1.0
  terminate_on_success: false
fine_features: true
gamma: 0.98
gradient_steps: 1
learning_rate: 0.0003
learning_starts: 10000
n_envs: 4
normalize: false
obs_frame: heading
policy: MlpPolicy
policy_kwargs: dict(net_arch=[256, 256, 256])
tau: 0.005
total_timesteps: 400000
train_freq: 1
