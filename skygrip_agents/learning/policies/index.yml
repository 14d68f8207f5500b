# The best from-scratch RL policy shipped for each env id, as `pretrained:rl` resolves it
# (see skygrip_agents.pretrained). Each entry names a folder <env_id>/<algo>/ beside this file:
#
#   SkyGrip-Hover-v0:
#     rl: ppo
#
SkyGrip-Align-v0:
  rl: ppo
SkyGrip-Approach-v0:
  rl: ppo
SkyGrip-Hover-v0:
  rl: ppo
