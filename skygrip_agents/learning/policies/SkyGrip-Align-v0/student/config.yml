act_dim: 6
algo: student
batch_size: 128
beta: 0.5
control_batch_size: 512
control_steps_per_round: 3000
controller:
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
  rounds: 6
  seed: 0
  source: /work/main/agents/policies/SkyGrip-Align-v0/dagger/policy.pt
  weight_decay: 1.0e-05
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
- action_loss: 0.002605556510388851
  aux_loss: 0.0043302765814587476
  contacts_flown: 0.0
  episodes: 30
  expert_share: 1.0
  fit_seconds: 208.7
  fly_seconds: 39.1
  in_view: 0.9214990138067061
  round: 0
  samples: 2535
  seen_loss: 0.000756924992272919
  success_flown: 1.0
- action_loss: 0.00433686189353466
  aux_loss: 0.004347189865075052
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.5
  fit_seconds: 149.7
  fly_seconds: 74.0
  in_view: 0.9165182987141444
  round: 1
  samples: 5055
  seen_loss: 0.0013781422548068652
  success_flown: 1.0
- action_loss: 0.00774889113381505
  aux_loss: 0.007562345840657751
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.25
  fit_seconds: 88.6
  fly_seconds: 73.4
  in_view: 0.8661695943384304
  round: 2
  samples: 7913
  seen_loss: 0.0062314521600152755
  success_flown: 0.9666666666666667
- action_loss: 0.012781326659023762
  aux_loss: 0.009411022703473767
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.125
  fit_seconds: 156.7
  fly_seconds: 61.3
  in_view: 0.847407803313736
  round: 3
  samples: 11226
  seen_loss: 0.008331574955385198
  success_flown: 1.0
- action_loss: 0.013491441495716572
  aux_loss: 0.006187861443807682
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.0625
  fit_seconds: 86.7
  fly_seconds: 49.9
  in_view: 0.8514261387824607
  round: 4
  samples: 14094
  seen_loss: 0.005411820639953172
  success_flown: 1.0
- action_loss: 0.012755349278450012
  aux_loss: 0.00874301460571587
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.03125
  fit_seconds: 90.5
  fly_seconds: 59.2
  in_view: 0.8480285539010652
  round: 5
  samples: 17931
  seen_loss: 0.0079226490494572
  success_flown: 0.9666666666666667
- action_loss: 0.015249919146299362
  aux_loss: 0.006997200342205663
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.015625
  fit_seconds: 104.4
  fly_seconds: 51.2
  in_view: 0.8587102338060559
  round: 6
  samples: 20872
  seen_loss: 0.0037637979844779086
  success_flown: 1.0
- action_loss: 0.017993589863181114
  aux_loss: 0.007809713397485514
  contacts_flown: 0.0
  episodes: 30
  expert_share: 0.0078125
  fit_seconds: 91.7
  fly_seconds: 70.4
  in_view: 0.8435754189944135
  round: 7
  samples: 25060
  seen_loss: 0.004665453152544311
  success_flown: 0.9
rounds: 8
seed: 0
steps_per_round: 600
target_noise:
- 0.005
- 0.02
track: true
track_gain: 0.2
weight_decay: 1.0e-05
