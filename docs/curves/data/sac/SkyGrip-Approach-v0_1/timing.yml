env_steps: 400000
env_steps_per_second: 57.2
n_envs: 4
resumed_from_steps: 0
wall_seconds: 6990.5
