act_dim: 6
algo: student
batch_size: 128
beta: 0.5
control_batch_size: 512
control_steps_per_round: 3000
env: SkyGrip-Align-v0
env_kwargs:
  obs_mode: rgbd
episodes_per_round: 30
image_size:
- 60
- 80
learning_rate: 0.001
obs_dim: 26
obs_frame: heading
obs_mode: rgbd
policy: cnn
round_log:
- action_loss: 0.00017724591729347593
  aux_loss: 0.002035509170188258
  contacts_flown: 0.0
  episodes: 30
  expert_share: 1.0
  fit_seconds: 177.6
  fly_seconds: 40.2
  round: 0
  samples: 2543
  success_flown: 1.0
- action_loss: 0.0003014462717207304
  aux_loss: 0.002798654864697407
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.5
  fit_seconds: 91.2
  fly_seconds: 52.1
  round: 1
  samples: 4926
  success_flown: 1.0
- action_loss: 0.0004568045086731824
  aux_loss: 0.003680591847902785
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.25
  fit_seconds: 76.3
  fly_seconds: 36.2
  round: 2
  samples: 7652
  success_flown: 1.0
- action_loss: 0.0009038862632587552
  aux_loss: 0.010528781614266337
  contacts_flown: 0.26666666666666666
  episodes: 30
  expert_share: 0.125
  fit_seconds: 85.2
  fly_seconds: 38.9
  round: 3
  samples: 11001
  success_flown: 0.7333333333333333
- action_loss: 0.0012776867940556258
  aux_loss: 0.032880697802950935
  contacts_flown: 0.16666666666666666
  episodes: 30
  expert_share: 0.0625
  fit_seconds: 174.3
  fly_seconds: 43.4
  round: 4
  samples: 14166
  success_flown: 0.7333333333333333
- action_loss: 0.0019728637967879573
  aux_loss: 0.343588026240468
  contacts_flown: 0.36666666666666664
  episodes: 30
  expert_share: 0.03125
  fit_seconds: 293.3
  fly_seconds: 104.2
  round: 5
  samples: 19399
  success_flown: 0.5666666666666667
- action_loss: 0.0019362090384432424
  aux_loss: 0.17088619681696096
  contacts_flown: 0.2
  episodes: 30
  expert_share: 0.015625
  fit_seconds: 592.7
  fly_seconds: 51.0
  round: 6
  samples: 22659
  success_flown: 0.8
- action_loss: 0.002079257055884227
  aux_loss: 0.10940383244305849
  contacts_flown: 0.1
  episodes: 30
  expert_share: 0.0078125
  fit_seconds: 688.4
  fly_seconds: 105.7
  round: 7
  samples: 26098
  success_flown: 0.9
rounds: 8
seed: 0
steps_per_round: 600
target_noise:
- 0.005
- 0.02
weight_decay: 1.0e-05
