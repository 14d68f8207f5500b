training: null
command:
- python scripts/collect_demos.py --env SkyGrip-Align-v0 --episodes 200 --dataset-id
  skygrip/align/expert-v0 --seed 0
- python train.py --algo bc --env SkyGrip-Align-v0 --seed 0 --dataset skygrip/align/expert-v0
selection: null
result: result.json
shipped_by:
  git:
    commit: 97b7d4538cb409083164a730a713f03abe56cc2c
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
  args.yml: c32a4903d12fdae959862d103a544836dd46b5df65e9e145404e5f4360bd9461
  command.txt: 7a1cf4ae7a966a9bb5c4516f650bf7bc80403bf19b95da157772a989d6f436c6
  config.yml: 6b46aed8b2c6a1059e3b4c222d57fb6229cb3f4e1f89bcd5687498e3f0573ef0
  policy.pt: c22cb9b881f19c035b44d6dfe5b87eb4d700ab1c0ef03b46620cc8542622d70d
  result.json: f2a20c340f8f03466b34f0c609f97446a278ffae6037c6be300697abbef36722
