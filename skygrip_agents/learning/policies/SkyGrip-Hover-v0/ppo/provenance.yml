training: null
command:
- python train.py --algo ppo --env SkyGrip-Hover-v0 --seed 1
selection: null
result: result.json
shipped_by:
  git:
    commit: d9f5e7ef7fb267bb0dcf09d34d610ceb4d071ac9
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
  args.yml: 23c39b962ca7bd455aeaab591a7f9fe0f1503d007a5324450a99557ecb7814a2
  command.txt: 0d4f375d0ff00be3c1b6e75cd3dc482f48284f23e4474327c85c3c56dcf5cf51
  config.yml: 36d58ebcf9c6a45a5c8669d1ccf8ca6f61c2be52925540c3eb6a18628289c28f
  model.zip: a538b41d1a00f73dd82db92af6e962a81edb43279608c8e8f2daeb66dfeaad02
  result.json: b9bdf1d3e65ebac39a7961ed8acad1d254641700d4173c6f4e46f09ed9fc99f5
  vecnormalize.pkl: dafc6d2f551da9e9ffdda11f3f0d685340519866e9b0d48d90ef3b81850a1795
