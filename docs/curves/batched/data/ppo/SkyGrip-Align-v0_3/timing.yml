env_steps: 802816
env_steps_per_second: 2144.0
n_envs: 64
resumed_from_steps: 0
total_wall_seconds: 382.9
vec_env: batched
wall_seconds: 374.5
