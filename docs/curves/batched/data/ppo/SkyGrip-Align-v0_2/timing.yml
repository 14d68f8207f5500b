env_steps: 802816
env_steps_per_second: 2256.8
n_envs: 64
resumed_from_steps: 0
total_wall_seconds: 366.5
vec_env: batched
wall_seconds: 355.7
