training:
  command: python train.py --algo ppo --env SkyGrip-Align-v0 --seed 0 --recipe ppo_robust
    --out runs/v32r3 --no-progress
  git:
    commit: 3cf370dc20ad7daa0fa1862c70b0b1088371ef5a
    dirty: false
  packages:
    skygrip: 0.3.0
    mujoco: 4.0.1
    numpy: 2.4.6
    gymnasium: 1.4.0
    stable-baselines3: 2.9.2
    torch: 2.13.0+cpu
    numba: 0.68.1
    minari: 0.5.4
  python: 3.11.7
  machine:
    cpu: AMD EPYC
    cores: 2
    system: Linux
  date: '2026-12-21T23:49:14+00:00'
  wall_seconds: 319.3
command:
- python train.py --algo ppo --env SkyGrip-Align-v0 --seed 0 --recipe ppo_robust
selection:
  rule: max success_rate - flower_contact_rate
  selected: checkpoint_1600000
  env: SkyGrip-Align-v0
  seed: 7000
  episodes: 100
  env_kwargs:
    randomize_faults: true
result: results/rl_robust_align_default.json
shipped_by:
  command: python scripts/ship_policy.py runs/v32r3/ppo/SkyGrip-Align-v0_1/selected
    --name rl_robust --result results/rl_robust_align_default.json
  git:
    commit: c5cfc1556543fa6fc8c854a1041dd9a119e45963
    dirty: true
  packages:
    skygrip: 0.3.0
    mujoco: 4.0.1
    numpy: 2.4.6
    gymnasium: 1.4.0
    stable-baselines3: 2.9.2
    torch: 2.13.0+cpu
    numba: 0.68.1
    minari: 0.5.4
  python: 3.11.7
  machine:
    cpu: AMD EPYC
    cores: 2
    system: Linux
  date: '2026-12-22T00:15:32+00:00'
files:
  args.yml: 121f18de54eb5f587c5cfcc4114c3ee6fd2524b930e2b1a84d4c6260dd8c09d6
  command.txt: 2ee32a41de1b867dad2d14eac13981426309cfd293311b366ccb2203337e8d96
  config.yml: 9292fd2346056a87a93f628a8c146b395cd583797a88d63a32989a6db063b246
  model.zip: 8db4fd72755e440460ec002956e541f2bc52f7b6b81ba965aded39e174183175
  result.json: 991ca878fccf7b0c1b3b42bde8bc6ba183202faa7b264a0cf6afab5ceacc10ae
  vecnormalize.pkl: e97f7de81e3472284b85c7230c537b8edd36e22c897fb973da719a626cf36bd2
