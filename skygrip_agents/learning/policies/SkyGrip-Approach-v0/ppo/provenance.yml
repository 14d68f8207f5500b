training: null
command:
- python train.py --algo ppo --env SkyGrip-Approach-v0 --seed 0 --env-kwargs closing_reward=20
  --eval-freq 50000
selection: null
result: result.json
shipped_by:
  git:
    commit: 14114e525f1f2229581c3be7e91cae19ddc0351a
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
  args.yml: 127d055943c0cecbe8549ecc624e84db4f763724b3e687d330bf2096daa09c9a
  command.txt: 036a8c911e5a1635e72a186d4ea38c64f2e798e97b92c48c65b50b9164e26320
  config.yml: fa75611c0d3b24139bf1f02a9cc95a48cafc65f4b6734f1680037b92f23973f2
  model.zip: 2bc402371d22b0feb5914a0a3b55522b2cd5d036062aa765112cabff0f2f642b
  result.json: 08eef56bf2329e96a082254d2c3746423f295b6534911f7db2dbe1e2a3de179d
  vecnormalize.pkl: 03a00157487e1bb8773771eaaff96b12aca0f95cba045ea5143fcafa8b938c69
