training: null
command:
- python train.py --algo student --env SkyGrip-Align-v0 --seed 0 --controller pretrained:dagger
selection: null
result: result.json
shipped_by:
  git:
    commit: 4f5f1ae0650a05a64788edb9c88972fdfa51299b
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
  args.yml: d435446bb05a8769c6178cd6b15f656d7de491631b0c7b50128cb4c582952bab
  command.txt: 0f26561d87070cb636da4342f04d5df138bf7faf98ea3288cb4f664d8f901772
  config.yml: 41cacf0edb231a4cf1bdd981e81f5e835b445c7eaa34a7e6ae36e8bf8c024cf8
  policy.pt: 7ff08935a5b2dce4f62f7c6f95b2ba578a5e284d72bfb08524b3210c22d881bd
  result.json: 27e390a6da60df145d3ceaa9f16b45488a4c5aa7cb241f481b484fe104c29413
