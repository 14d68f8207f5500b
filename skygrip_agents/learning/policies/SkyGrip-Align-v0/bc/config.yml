act_dim: 6
algo: bc
batch_size: 512
dataset: skygrip/align/expert-v0
env: SkyGrip-Align-v0
epochs: 60
final_loss: 0.0011275575961917639
hidden:
- 256
- 256
learning_rate: 0.001
obs_dim: 32
obs_frame: heading
obs_mode: state
seed: 0
weight_decay: 1.0e-05
