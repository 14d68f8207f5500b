env_steps: 602112
env_steps_per_second: 3285.8
n_envs: 64
resumed_from_steps: 0
total_wall_seconds: 193.5
vec_env: batched
wall_seconds: 183.2
