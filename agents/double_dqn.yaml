# Double DQN: double targets, no dueling head, no masks.
# Shared hyperparameters: agents/base/dqn_family.yaml; this file sets only what differs.
base: dqn_family
description: "Double DQN: double targets, no dueling head, no masks"
dueling: false
double_q: true
use_masking: false
