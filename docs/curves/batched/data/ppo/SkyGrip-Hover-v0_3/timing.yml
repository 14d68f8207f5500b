env_steps: 602112
env_steps_per_second: 3011.2
n_envs: 64
resumed_from_steps: 0
total_wall_seconds: 211.3
vec_env: batched
wall_seconds: 200.0
