training: null
command:
- python scripts/train_detector.py
settings:
  samples: 6000
  epochs: 8
  seed: 0
metrics: null
shipped_by:
  git:
    commit: 52c93e34f46fd213c96090ea23b4ef43248ee7a0
    dirty: null
  note: 'recorded afterwards (0.3.0) from git history: the weights were trained with
    the script''s defaults and committed in shipped_by.git (renames aside); the training
    machine and metrics were not recorded (scripts/train_detector.py writes them now)'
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
    date: '2026-12-21T22:59:10+00:00'
files:
  center_net.pt: 543c60554d328cba8dbe467b453b483296ec396550b1c25cc5541a3e53ca387a
