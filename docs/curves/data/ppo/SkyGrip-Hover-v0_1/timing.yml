env_steps: 401408
env_steps_per_second: 487.2
n_envs: 8
resumed_from_steps: 0
wall_seconds: 823.8
