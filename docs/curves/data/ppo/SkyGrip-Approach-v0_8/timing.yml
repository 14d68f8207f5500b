env_steps: 800768
env_steps_per_second: 263.1
n_envs: 8
resumed_from_steps: 0
wall_seconds: 3043.1
