act_dim: 6
algo: dagger
batch_size: 512
beta: 0.8
env: SkyGrip-Approach-v0
env_kwargs: {}
episodes_per_round: 40
epochs: 60
final_loss: 0.0015602229395881295
fine_features: true
hidden:
- 256
- 256
hold_margin: 0.03
learning_rate: 0.001
obs_dim: 38
obs_frame: heading
obs_mode: state
round_log:
- episodes: 40
  expert_share: 1.0
  loss: 0.0009821540443226695
  round: 0
  samples: 10630
  success_flown: 1.0
- episodes: 40
  expert_share: 0.8
  loss: 0.0012186578242108226
  round: 1
  samples: 20845
  success_flown: 0.975
- episodes: 40
  expert_share: 0.6400000000000001
  loss: 0.0012112968834117055
  round: 2
  samples: 30675
  success_flown: 0.975
- episodes: 40
  expert_share: 0.5120000000000001
  loss: 0.0013250111369416118
  round: 3
  samples: 40775
  success_flown: 0.975
- episodes: 40
  expert_share: 0.4096000000000001
  loss: 0.001278422074392438
  round: 4
  samples: 50664
  success_flown: 1.0
- episodes: 40
  expert_share: 0.3276800000000001
  loss: 0.0012928840005770326
  round: 5
  samples: 60565
  success_flown: 0.95
- episodes: 40
  expert_share: 0.2621440000000001
  loss: 0.0013448966201394796
  round: 6
  samples: 70790
  success_flown: 1.0
- episodes: 40
  expert_share: 0.20971520000000007
  loss: 0.0015602229395881295
  round: 7
  samples: 81554
  success_flown: 1.0
rounds: 8
seed: 0
weight_decay: 1.0e-05
