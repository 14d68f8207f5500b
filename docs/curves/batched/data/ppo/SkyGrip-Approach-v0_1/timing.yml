env_steps: 1601536
env_steps_per_second: 1946.9
n_envs: 64
resumed_from_steps: 0
total_wall_seconds: 1143.4
vec_env: batched
wall_seconds: 822.6
