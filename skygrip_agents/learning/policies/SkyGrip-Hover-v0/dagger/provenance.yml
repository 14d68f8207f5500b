training: null
command:
- python train.py --algo dagger --env SkyGrip-Hover-v0 --seed 0
selection: null
result: result.json
shipped_by:
  git:
    commit: 6b31bff3161fb4970059669330713557c645b933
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
  args.yml: 09a15a9a63e287b4b3833c0bf73be986e26daac9b35d71b65c43cd5528e3d068
  command.txt: 6c51d6da93ac13c72d6f0a2111047e9a0633d789e2ccd6c1764fe447164f5b65
  config.yml: 4bceacd717ec5acafd276b04f8d93ea2e585331d23f7d0873951a36076dd5e3d
  policy.pt: 6191eeaa4c5e426f83d72326ab76bd5c17c45f709f27b0a3d294d4c3253c094f
  result.json: 7750c204ebf90f1d7a30958d641a1f41e3f9d674f5852f67604c6aadb2f9a42f
