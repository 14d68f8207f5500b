env_steps: 1601536
env_steps_per_second: 2800.5
n_envs: 64
resumed_from_steps: 0
total_wall_seconds: 741.0
vec_env: batched
wall_seconds: 571.9
