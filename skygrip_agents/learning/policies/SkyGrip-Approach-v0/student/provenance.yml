training: null
command:
- python train.py --algo student --env SkyGrip-Approach-v0 --seed 0 --controller pretrained:bc
  --near-weight 1.0 --scan --perception-steps 1800
- python scripts/ship_policy.py RUN --clearance-reflex 0.01 --track-check
selection: null
result: result.json
shipped_by:
  git:
    commit: e2012ca34ee439204eb60dcf3dc8030c25ed2d74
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
  args.yml: 726c0b36435b3a170daf131bd3c002e622304b4cc69d47a697cb75aa94fd68aa
  command.txt: d617af1c8dca6c57a2be5a4784c2245655e54e0f4cb7c74c555b641d41b11786
  config.yml: 90134e24b50741da78450053c563f9f306bcff51fe397f1d237befb957d1e04e
  policy.pt: 2b076e4e39e964fbde1d0a3fa2aba50264c8f2ad623547e1b455a720735f58c6
  result.json: 9624be2e6d1ead884a0cb3ec54930727b56c31b59b4b5f9e7ddf44f1674eb56b
