training: null
command:
- python train.py --algo dagger --env SkyGrip-Approach-v0 --seed 0 --rounds 8 --fine-features
  --beta 0.8
- python scripts/ship_policy.py RUN --hold-margin 0.03
selection: null
result: result.json
shipped_by:
  git:
    commit: 59658094dfe223fb822736a56f7a1b547b8fa729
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
  args.yml: 2d2df71bf2c94e252368229c6cee2d7084405fd2757745abbcd173f9b30817ef
  command.txt: c2a2e275f82394cf6790e4fd0a02152c3949b9dbc23cd128ea4ce35573089d3a
  config.yml: bd07981b434f0162469ca6cb9285c62ab4f65dc5c4fd5f6c0f5dedd6a7775c68
  policy.pt: d88fcf53f7869c46a78f687f8a8bd66d05fd5e8e22092fd59e8bbb4190a45378
  result.json: 8b082dd5e6bbca7c0fe8c7a6a5775a5485022c6eebfbe6812f2838cf6c339247
