training: null
command:
- python train.py --algo ppo --env SkyGrip-Align-v0 --seed 0 --timesteps 1500000
- '# (hyperparams/ppo.yml''s Align recipe with a 1.5M-step budget; the recipe now
  says 400k, which gave 100% / 1.34 cm)'
selection: null
result: result.json
shipped_by:
  git:
    commit: f52b7f977c579476adbbc5fb6339620b570c0409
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
  args.yml: 7dc93689b90bfd4f3824120e6765158b0f49aeabcddfb62261f7a2bc648f5b8f
  command.txt: d89da6b19fad4ea2d3244316b613486b54f384ed78bbf62a4f09ca23839838c8
  config.yml: 281a37bbf0aa8ec97e6f983071c64d1b75cd1f948a7cce44b070e955df079c52
  model.zip: 697f76ff5077550e6d808b43621bc5d67a640643114b3f9c04d2800e19a2529f
  result.json: 440a975e77f31c99bf20de413780d53841ba8f3f401d4d7007f81dc9e01cd244
  vecnormalize.pkl: 2d6982464ba24a9ff18a916a224c476e65cd2e8417e2a37aefe04391701084ca
