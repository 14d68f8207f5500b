training: null
command:
- python train.py --algo bc --env SkyGrip-Hover-v0 --seed 0 --dataset skygrip/hover/expert-v0
selection: null
result: result.json
shipped_by:
  git:
    commit: 7aaf0d545eaa79970983dd6c3caaddfaf31f33cf
    dirty: null
  note: 'recorded afterwards (0.3.0) from git history: the run''s training commit
    and machine were not recorded when this policy shipped; shipped_by.git names the
    commit that last changed the weights (renames aside)'
  recorded_by:
    command: (the provenance of the files shipped before 0.3.0, recorded from git
      history)
    git:
      commit: a69a2f75f773863e5ba3cab4bbe6da0c833c0881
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
    date: '2026-12-21T22:59:09+00:00'
files:
  args.yml: 741d824df010857238c1e2e454c605f5a7bfbac82838dc6a8d813d80cd27e0b1
  command.txt: f54cd8cb4da4624a810e38b2d4d3065ea5521e794b7c9b5370630913bd548151
  config.yml: 45c9e77bf633b4cdc6df98f16ddb9709560f8f2bd01c13dd3b389e6bf382c536
  policy.pt: 138f242b6484c521699a1254a0c621d40b3a63553248a0e9a8dee3c35bacea4b
  result.json: b727dbf5da056f3ff4be43573276db1add743fe1b7db24d1980e07746305b713
