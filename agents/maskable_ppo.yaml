# MaskablePPO (sb3-contrib): the on-policy masked baseline, same budget as the DQN family.
# Its own hyperparameter names (sb3-contrib's), see tubeclimb/config/agent.py.
algo: maskable_ppo
description: "MaskablePPO (sb3-contrib): masked on-policy baseline"
# Tuned on square_patch (docs/tuning.md): 18 trials of Optuna TPE (seed 0) over learning_rate,
# n_steps, ent_coef and batch_size, 8,192 steps per trial, training seed 0; objective: success
# rate on the task's 20 fixed cases (overall score as tie-break). Best, trial 9: success 0.90,
# score 1.624 (the previous values, trial 0: 0.65, -0.549). Command:
#   tubeclimb tune --agent maskable_ppo --env square_patch --trials 18 --timesteps 8192
# Previous values: learning_rate 3.0e-4, n_steps 1024, batch_size 64, ent_coef 0.01.
learning_rate: 2.782328503621382e-3   # trial 9's draw, unrounded so that it reproduces
n_steps: 512
batch_size: 128
n_epochs: 10
discount: 0.95
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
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
