env_steps: 802816
env_steps_per_second: 2048.1
n_envs: 64
resumed_from_steps: 0
total_wall_seconds: 404.1
vec_env: batched
wall_seconds: 392.0
