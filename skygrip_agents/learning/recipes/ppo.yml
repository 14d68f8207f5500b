# PPO hyperparameters keyed by env id (rl-baselines3-zoo style). "default" applies to every id;
# `env_kwargs` are documented env constructor arguments of the recipe (evaluation uses the defaults).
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
SkyGrip-Hover-v0:
  total_timesteps: 400000
  # Train on whole 10 s episodes: the dense reward then pays for holding precisely, not
  # only for reaching the 5 cm ball once (the default ends the episode when the hold completes).
  env_kwargs: {terminate_on_success: false}
SkyGrip-Align-v0:
  total_timesteps: 400000
  # Flowers face every direction: in the heading frame (skygrip_env.HeadingFrame) the same
  # manoeuvre reads the same whatever the heading. World-frame observations: 52% at 1M steps;
  # heading frame: training evaluations at 100% from 260k steps (1.5M-step run, seed 0).
  obs_frame: heading
  env_kwargs: {terminate_on_success: false}
SkyGrip-Approach-v0:
  # 1.5M steps before approach_reward; with it a pilot (seed 1) was at 80-90% from 300k.
  # 600k steps with the closing barrier below: 3 seeds 95.7 +- 3.2%, 2.3% contacts, 2.71 cm.
  total_timesteps: 800000
  # best_model.zip (best mean reward over 10 evaluation episodes) cannot see a contact rate of a
  # few percent: pick among it and the checkpoints (every 200k steps) on development seeds
  # 7000-7099, success less contacts (skygrip_agents.selection; RUN/selected/). 800k steps:
  # best_model.zip 92.7 +- 5.5%, 3.7% contacts; selected 95.7 +- 3.8%, 0.7%, 1.84 cm.
  select_checkpoint: {episodes: 100, seed: 7000}
  obs_frame: heading
  # The target starts 1-4 m away: squashed copies of target_rel and uav_vel
  # (skygrip_env.FineFeatures) keep the last centimetres visible after normalization.
  fine_features: true
  # clearance_reward: 2.0 (a soft barrier on the plate's clearance) was tried with PPO and
  # made it worse: 3 seeds 40 +- 45% success, 34% contacts (without it: 81 +- 13%, 18%); on top
  # of facing and approach below, 81 +- 16% and 18% contacts (without it: 91 +- 10%, 8%).
  # Without facing_reward, PPO held with the body and plate turned 10-75 deg from the flower
  # (the expert: within 6 deg), which brings a plate corner into it. Without approach_reward
  # (the distance term is flat beyond ~1 m) one seed in three hovered 1.4-1.9 m out for 1.5M steps.
  # closing_reward: PPO's contacts were arrivals, through the target into the petals at 0.3-0.4
  # m/s; with the closing barrier 3 seeds 95.7 +- 3.2% success, 2.3% contacts (without it, the
  # same session: 85.0 +- 9.6%, 12.0%), but holding looser (2.71 cm median against 1.58 cm).
  env_kwargs: {terminate_on_success: false, facing_reward: 1.0, approach_reward: 1.0, closing_reward: 20.0}
