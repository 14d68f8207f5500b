env_steps: 600064
env_steps_per_second: 193.0
n_envs: 8
resumed_from_steps: 0
wall_seconds: 3109.4
