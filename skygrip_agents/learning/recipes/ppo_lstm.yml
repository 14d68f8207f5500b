# Recurrent PPO (sb3-contrib's RecurrentPPO: `train.py --algo ppo_lstm`): ppo.yml's recipe with an
# LSTM policy, which carries what it has seen through the episode (wind, a weak rotor, a delay).
# Not tuned beyond ppo.yml; what it gave: docs/changelog.md.
default:
  policy: MlpLstmPolicy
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
  # a 64-unit LSTM (actor and critic each) before the 128 x 128 nets
  policy_kwargs: "dict(lstm_hidden_size=64, net_arch=dict(pi=[128, 128], vf=[128, 128]), log_std_init=-1.0)"
SkyGrip-Hover-v0:
  # twice the epochs and a learning rate falling from 5e-4 to 0: at 400k steps, 5 epochs and a constant
  # 3e-4 the hold was 1.5-3.1 cm; 10 epochs took 600k steps to 0.5 cm; with the falling rate 400k held
  # 0.8-1.1 cm (development seeds), 600k keeps both and the falling rate
  total_timesteps: 600000
  n_epochs: 10
  learning_rate: lin_5e-4
  # whole episodes: the dense reward then pays for holding, not for reaching the ball once
  env_kwargs: {terminate_on_success: false}
SkyGrip-Align-v0:
  total_timesteps: 800000
  # flowers face every direction: the same manoeuvre reads the same in the heading frame
  obs_frame: heading
  env_kwargs: {terminate_on_success: false}
SkyGrip-Approach-v0:
  total_timesteps: 1600000
  # the model is picked on development seeds, success less contacts (a reward cannot see a few % contacts)
  select_checkpoint: {episodes: 100, seed: 7000}
  obs_frame: heading
  # the target starts 1-4 m away: squashed copies keep the last centimetres visible
  fine_features: true
  # facing: hold facing the flower; approach: pull from afar; closing: arrive slowly
  env_kwargs: {terminate_on_success: false, facing_reward: 1.0, approach_reward: 1.0, closing_reward: 20.0}
