training: null
command:
- python train.py --algo bc --env SkyGrip-Approach-v0 --seed 0 --dataset skygrip/approach/expert-v0
  --fine-features
selection: null
result: result.json
shipped_by:
  git:
    commit: e70f09c1cba976117b29ea24376273f259588bd5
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
  args.yml: 15edc2f923e59a0922b3f81ed6fc4ea44c51560db4c0484aff00a5f6104502a9
  command.txt: b8cca326156450d310d03ff5437e1b085cd1447f1da841aaa084290a5531673d
  config.yml: 1f4479a73906226e8073ae77c02a428e1a1ae7e63351d86a2ba5fa178655d503
  policy.pt: 59566206e8a9c6ed9d09bcb8c8e1ec5d564f0ce3c31aa10ed88a27736a95adcc
  result.json: 3fc2608023359a71a300d8c6b51ff19b83514024ced5c059a0b459eaf2be7b48
