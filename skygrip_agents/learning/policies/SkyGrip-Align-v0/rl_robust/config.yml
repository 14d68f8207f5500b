batch_size: 1024
clip_range: 0.2
ent_coef: 0.0
env_kwargs:
  randomize_faults: true
  terminate_on_success: false
eval_freq: 100000
frame_stack: 4
gae_lambda: 0.95
gamma: 0.99
learning_rate: 0.0003
n_envs: 64
n_epochs: 5
n_steps: 64
normalize: true
obs_frame: heading
policy: MlpPolicy
policy_kwargs: dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-1.0)
select_checkpoint:
  env_kwargs:
    randomize_faults: true
  episodes: 100
  seed: 7000
torch_threads: 2
total_timesteps: 1600000
