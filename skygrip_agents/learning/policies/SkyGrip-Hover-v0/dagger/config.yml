act_dim: 6
algo: dagger
batch_size: 512
beta: 0.5
env: SkyGrip-Hover-v0
env_kwargs: {}
episodes_per_round: 40
epochs: 60
final_loss: 0.0021997266449034214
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
  loss: 0.0010924400994554162
  round: 0
  samples: 6476
  success_flown: 1.0
- episodes: 40
  expert_share: 0.5
  loss: 0.0013064509257674217
  round: 1
  samples: 12833
  success_flown: 1.0
- episodes: 40
  expert_share: 0.25
  loss: 0.0014381400542333722
  round: 2
  samples: 19296
  success_flown: 1.0
- episodes: 40
  expert_share: 0.125
  loss: 0.0015842171851545572
  round: 3
  samples: 26566
  success_flown: 1.0
- episodes: 40
  expert_share: 0.0625
  loss: 0.0026775780133903027
  round: 4
  samples: 33843
  success_flown: 1.0
- episodes: 40
  expert_share: 0.03125
  loss: 0.0021997266449034214
  round: 5
  samples: 40981
  success_flown: 1.0
rounds: 6
seed: 0
weight_decay: 1.0e-05
