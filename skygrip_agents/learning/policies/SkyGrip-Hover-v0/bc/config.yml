act_dim: 6
algo: bc
batch_size: 512
dataset: skygrip/hover/expert-v0
env: SkyGrip-Hover-v0
epochs: 60
final_loss: 0.0012472406961023808
fine_features: false
hidden:
- 256
- 256
learning_rate: 0.001
obs_dim: 32
obs_frame: heading
obs_mode: state
seed: 0
weight_decay: 1.0e-05
