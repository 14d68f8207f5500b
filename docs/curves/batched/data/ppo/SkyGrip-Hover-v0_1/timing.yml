env_steps: 602112
env_steps_per_second: 3150.9
n_envs: 64
resumed_from_steps: 0
total_wall_seconds: 202.1
vec_env: batched
wall_seconds: 191.1
