# MaskablePPO (sb3-contrib): the on-policy masked baseline, same budget as the DQN family.
# Its own hyperparameter names (sb3-contrib's), see tubeclimb/config/agent.py.
algo: maskable_ppo
description: "MaskablePPO (sb3-contrib): masked on-policy baseline"
learning_rate: 3.0e-4
n_steps: 1024
batch_size: 64
n_epochs: 10
discount: 0.95
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.01
vf_coef: 0.5
max_grad_norm: 0.5
max_steps_per_episode: null
max_episodes: null
total_timesteps: 80000       # the DQN family's budget
n_envs: 1
net_arch: [64, 64]
activation: relu
eval_freq: 4000
checkpoint_freq: 25000
device: cpu
