env_steps: 800768
env_steps_per_second: 274.3
n_envs: 8
resumed_from_steps: 0
wall_seconds: 2919.5
