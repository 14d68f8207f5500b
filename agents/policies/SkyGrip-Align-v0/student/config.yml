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
- action_loss: 0.0001843828268465586
  aux_loss: 0.0055802858667448165
  contacts_flown: 0.0
  episodes: 30
  expert_share: 1.0
  fit_seconds: 301.7
  fly_seconds: 99.8
  in_view: 0.9355092410538733
  round: 0
  samples: 2543
  seen_loss: 0.002662324768001175
  success_flown: 1.0
- action_loss: 0.00033569254291554294
  aux_loss: 0.007278816301065186
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.5
  fit_seconds: 353.8
  fly_seconds: 139.3
  in_view: 0.9018102029621503
  round: 1
  samples: 5469
  seen_loss: 0.0032129620138221073
  success_flown: 1.0
- action_loss: 0.0005058558901267436
  aux_loss: 0.013161148480139672
  contacts_flown: 0.03333333333333333
  episodes: 30
  expert_share: 0.25
  fit_seconds: 393.9
  fly_seconds: 136.8
  in_view: 0.8995835812016657
  round: 2
  samples: 8405
  seen_loss: 0.00475907871259551
  success_flown: 0.9333333333333333
- action_loss: 0.0007149912624542291
  aux_loss: 0.010277184292984505
  contacts_flown: 0.23333333333333334
  episodes: 30
  expert_share: 0.125
  fit_seconds: 535.9
  fly_seconds: 182.9
  in_view: 0.8974766190224105
  round: 3
  samples: 11334
  seen_loss: 0.005742248612417219
  success_flown: 0.7666666666666667
- action_loss: 0.0009385894784160579
  aux_loss: 0.010907389922067523
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.0625
  fit_seconds: 137.1
  fly_seconds: 59.7
  in_view: 0.9035333333333333
  round: 4
  samples: 15000
  seen_loss: 0.0033894746940253146
  success_flown: 0.9666666666666667
- action_loss: 0.0011731632290563237
  aux_loss: 0.012291378621011973
  contacts_flown: 0.06666666666666667
  episodes: 30
  expert_share: 0.03125
  fit_seconds: 161.0
  fly_seconds: 43.6
  in_view: 0.9031275496328529
  round: 5
  samples: 18385
  seen_loss: 0.00848495381463484
  success_flown: 0.9
- action_loss: 0.0013505251740571112
  aux_loss: 0.010648355601976316
  contacts_flown: 0.1
  episodes: 30
  expert_share: 0.015625
  fit_seconds: 246.5
  fly_seconds: 64.3
  in_view: 0.8784662632101888
  round: 6
  samples: 22142
  seen_loss: 0.007099075546648237
  success_flown: 0.8333333333333334
- action_loss: 0.0014274345295658957
  aux_loss: 0.008667393145151437
  contacts_flown: 0.03333333333333333
  episodes: 30
  expert_share: 0.0078125
  fit_seconds: 242.2
  fly_seconds: 46.4
  in_view: 0.8879198442317053
  round: 7
  samples: 24652
  seen_loss: 0.0028518220610370313
  success_flown: 0.9666666666666667
rounds: 8
seed: 0
steps_per_round: 600
target_noise:
- 0.005
- 0.02
track: true
track_gain: 0.2
weight_decay: 1.0e-05
