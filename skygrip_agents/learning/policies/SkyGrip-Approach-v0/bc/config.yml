act_dim: 6
algo: bc
batch_size: 512
dataset: skygrip/approach/expert-v0
env: SkyGrip-Approach-v0
epochs: 60
final_loss: 0.001181269995868206
fine_features: true
hidden:
- 256
- 256
learning_rate: 0.001
obs_dim: 38
obs_frame: heading
obs_mode: state
seed: 0
weight_decay: 1.0e-05
