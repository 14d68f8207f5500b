# PPO under fault randomization (skygrip_env.fault_randomization: a fault set per episode; wind,
# latency, mass, rotor loss, and in rgbd the camera faults): ppo.yml's recipe with randomize_faults on
# and twice the steps. skygrip-train --algo ppo --env SkyGrip-Align-v0 --recipe ppo_robust
default:
  policy: MlpPolicy
  # 64 batched envs (train.py --vec-env batched: SkyGripVectorEnv, physics on both cores),
  # 64-step rollouts (4,096 steps), 4 minibatches of 1,024, 5 epochs, 128 x 128 nets, torch on
  # both cores while it learns: chosen for throughput (benchmarks/train_speed.py)
  n_envs: 64
  total_timesteps: 2000000
  normalize: true
  learning_rate: 3.0e-4
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  torch_threads: 2
  eval_freq: 100000
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-1.0)"
SkyGrip-Hover-v0:
  total_timesteps: 800000
  env_kwargs: {terminate_on_success: false, randomize_faults: true}
SkyGrip-Align-v0:
  total_timesteps: 1600000
  obs_frame: heading
  # the last 4 observations (80 ms): under 40 ms action latency the policy without them touched the
  # flower in most episodes; with them it holds (development seeds; 16 observations did worse)
  frame_stack: 4
  # picked on development seeds under the same random faults, success less contacts
  select_checkpoint: {episodes: 100, seed: 7000, env_kwargs: {randomize_faults: true}}
  env_kwargs: {terminate_on_success: false, randomize_faults: true}
SkyGrip-Approach-v0:
  total_timesteps: 3200000
  select_checkpoint: {episodes: 100, seed: 7000, env_kwargs: {randomize_faults: true}}
  obs_frame: heading
  fine_features: true
  env_kwargs: {terminate_on_success: false, facing_reward: 1.0, approach_reward: 1.0, closing_reward: 20.0,
               randomize_faults: true}
