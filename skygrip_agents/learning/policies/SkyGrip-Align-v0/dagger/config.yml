act_dim: 6
algo: dagger
batch_size: 512
beta: 0.5
env: SkyGrip-Align-v0
env_kwargs: {}
episodes_per_round: 40
epochs: 60
final_loss: 0.0013896996388211846
hidden:
- 256
- 256
learning_rate: 0.001
obs_dim: 32
obs_frame: heading
obs_mode: state
round_log:
- episodes: 40
  expert_share: 1.0
  loss: 0.0007901734206825495
  round: 0
  samples: 3496
  success_flown: 1.0
- episodes: 40
  expert_share: 0.5
  loss: 0.0009650150896050036
  round: 1
  samples: 6912
  success_flown: 1.0
- episodes: 40
  expert_share: 0.25
  loss: 0.001198908663354814
  round: 2
  samples: 10010
  success_flown: 1.0
- episodes: 40
  expert_share: 0.125
  loss: 0.0012534973211586475
  round: 3
  samples: 13771
  success_flown: 1.0
- episodes: 40
  expert_share: 0.0625
  loss: 0.0015154228312894702
  round: 4
  samples: 17861
  success_flown: 0.9
- episodes: 40
  expert_share: 0.03125
  loss: 0.0013896996388211846
  round: 5
  samples: 21602
  success_flown: 0.95
rounds: 6
seed: 0
weight_decay: 1.0e-05
