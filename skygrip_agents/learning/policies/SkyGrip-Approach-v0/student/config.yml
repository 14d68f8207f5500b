act_dim: 6
algo: student
batch_size: 128
beta: 0.5
clearance_reflex: 0.01
control_batch_size: 512
control_steps_per_round: 3000
controller:
  act_dim: 6
  algo: bc
  batch_size: 512
  dataset: skygrip/approach/expert-v0
  env: SkyGrip-Approach-v0
  epochs: 60
  final_loss: 0.001181269995868206
  fine_features: true
  hidden:
  - 256
  - 256
  learning_rate: 0.001
  obs_dim: 38
  obs_frame: heading
  obs_mode: state
  seed: 0
  source: /work/main/agents/policies/SkyGrip-Approach-v0/bc/policy.pt
  weight_decay: 1.0e-05
env: SkyGrip-Approach-v0
env_kwargs:
  obs_mode: rgbd
episodes_per_round: 30
image_size:
- 60
- 80
learning_rate: 0.001
near_weight: 1.0
obs_dim: 26
obs_frame: heading
obs_mode: rgbd
policy: cnn
round_log:
- action_loss: 0.0012074931291863322
  aux_loss: 0.00724055519224041
  contacts_flown: 0.0
  episodes: 30
  expert_share: 1.0
  fit_seconds: 293.1
  fly_seconds: 278.7
  in_view: 0.9355527638190955
  round: 0
  samples: 7960
  seen_loss: 0.0022162888148563476
  success_flown: 1.0
- action_loss: 0.002799000358209014
  aux_loss: 0.008140989946615365
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.5
  fit_seconds: 261.3
  fly_seconds: 170.8
  in_view: 0.8996323743945848
  round: 1
  samples: 17137
  seen_loss: 0.003878747123917492
  success_flown: 1.0
- action_loss: 0.012027175165712833
  aux_loss: 0.008204694588979084
  contacts_flown: 0.06666666666666667
  episodes: 30
  expert_share: 0.25
  fit_seconds: 279.8
  fly_seconds: 247.9
  in_view: 0.6632900770222075
  round: 2
  samples: 33367
  seen_loss: 0.003243162962482731
  success_flown: 0.5666666666666667
- action_loss: 0.017489386722445488
  aux_loss: 0.00963801635791444
  contacts_flown: 0.06666666666666667
  episodes: 30
  expert_share: 0.125
  fit_seconds: 251.5
  fly_seconds: 165.3
  in_view: 0.6688553844745934
  round: 3
  samples: 43709
  seen_loss: 0.0020675304542237425
  success_flown: 0.8666666666666667
- action_loss: 0.025784626603126526
  aux_loss: 0.014519125052417318
  contacts_flown: 0.06666666666666667
  episodes: 30
  expert_share: 0.0625
  fit_seconds: 220.7
  fly_seconds: 159.3
  in_view: 0.6765942471893464
  round: 4
  samples: 53991
  seen_loss: 0.0026942032173691488
  success_flown: 0.8666666666666667
- action_loss: 0.03142758831381798
  aux_loss: 0.011960466876108614
  contacts_flown: 0.4666666666666667
  episodes: 30
  expert_share: 0.03125
  fit_seconds: 236.7
  fly_seconds: 132.0
  in_view: 0.7056408142558184
  round: 5
  samples: 63076
  seen_loss: 0.0018168276395246923
  success_flown: 0.5333333333333333
- action_loss: 0.034179870039224625
  aux_loss: 0.012960629905056623
  contacts_flown: 0.13333333333333333
  episodes: 30
  expert_share: 0.015625
  fit_seconds: 345.5
  fly_seconds: 123.4
  in_view: 0.7336724969166947
  round: 6
  samples: 71352
  seen_loss: 0.0014774912892436178
  success_flown: 0.8666666666666667
- action_loss: 0.04718872904777527
  aux_loss: 0.01337639103229675
  contacts_flown: 0.1
  episodes: 30
  expert_share: 0.0078125
  fit_seconds: 227.5
  fly_seconds: 297.1
  in_view: 0.7449419568822554
  round: 7
  samples: 81405
  seen_loss: 0.002148673880937066
  success_flown: 0.9
rounds: 8
scan: true
seed: 0
steps_per_round: 1800
target_noise:
- 0.005
- 0.02
track: true
track_check: true
track_gain: 0.2
weight_decay: 1.0e-05
