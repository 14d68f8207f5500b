training: null
command:
- python train.py --algo dagger --env SkyGrip-Align-v0 --seed 0
selection: null
result: result.json
shipped_by:
  git:
    commit: 4b13777a940d7ca087aac5ea2168625aed5aedf3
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
  args.yml: 58104ddfb2d38dc3fc91516cd0dfe0e09cefb26b51bb6453a0475eaf623d906d
  command.txt: f31134182f9e4a9fb3964999a09fa822420f4b852268cab771e193dc087ef40d
  config.yml: 8dc07d1a4afd4d2d11cb848002b9941f07a49c93f4fe8f35ed7f70645f89652e
  policy.pt: e64e3db4495565ecfe1fe1660bdb30366ca8ed9c28c24c56bec4c31a3cde5bc9
  result.json: c89e09274c2a835470efe172ba55cfcaacad6379b13e5e0b866b14d878511d0d
