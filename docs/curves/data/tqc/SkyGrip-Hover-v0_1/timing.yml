env_steps: 100000
env_steps_per_second: 24.6
n_envs: 4
resumed_from_steps: 0
wall_seconds: 4061.6
