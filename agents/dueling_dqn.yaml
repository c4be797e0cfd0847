# Dueling DQN: dueling head, no double targets, no masks.
# Shared hyperparameters: agents/base/dqn_family.yaml; this file sets only what differs.
base: dqn_family
description: "Dueling DQN: dueling head, no double targets, no masks"
dueling: true
double_q: false
use_masking: false
