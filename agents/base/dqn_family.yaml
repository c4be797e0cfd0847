# Base of the DQN family (md3qn, d3qn, dqn, double_dqn, dueling_dqn): every hyperparameter
# they share. Each variant file names this one with `base: dqn_family` and sets only its three
# flags (dueling, double_q, use_masking) and its description, so each comparison isolates one
# component. A base is not an agent itself: `--agent` takes the variants in agents/.
# Override any key with --set key=value; a run folder's config.yml holds the merged result.
algo: md3qn
per_leg: true              # the paper's four networks, routed by the swing-leg one-hot
share_trunk: false
leg_batches: null          # null: as per_leg (each gradient step: the leg that just moved, on
                           # its own transitions); so --set per_leg=false alone is consistent
# Algorithm 2's hyperparameters (paper names; mapping to SB3 in tubeclimb/config/agent.py).
# The paper does not publish its values: these are ours, chosen on the default task.
learning_rate: 5.0e-4       # lr, Adam
batch_size: 64              # bs
discount: 0.95              # gamma; a learned episode takes about 10 foot moves
epsilon_start: 1.0          # attenuation parameter at the start
epsilon_decay: 0.9997       # attenuation rate: eps <- max(eps_min, eps * rate) after every step
epsilon_decay_unit: step    # (0.9997 ** 10000 = 0.05: ten thousand moves of exploration)
epsilon_min: 0.05           # minimum attenuation value
target_update_freq: 1       # freq: Polyak update of the target network every env step ...
tau: 0.005                  # ... with this coefficient (a time constant of 200 steps)
max_steps_per_episode: null # null: the task's termination.max_steps
max_episodes: 20000         # stops training early when reached
replay_size: 50000          # experience pool
# SB3 settings Algorithm 2 implies: train after every step once the pool holds a warm-up.
learning_starts: 1000       # masked uniform random moves before the first update
train_freq: 1
gradient_steps: 1
max_grad_norm: 10.0
# Run settings
total_timesteps: 80000       # about 8 minutes on 2 cores (about 170 steps/s while training)
n_envs: 1
net_arch: [64, 64]          # two hidden layers of 64, linear output of N Q-values
activation: relu
eval_freq: 4000             # masked evaluation on the task's fixed episodes
checkpoint_freq: 25000      # model + replay buffer, for --resume
device: cpu
