# DQN: no double targets, no dueling head, no masks (same per-leg networks).
# Shared hyperparameters: agents/base/dqn_family.yaml; this file sets only what differs.
base: dqn_family
description: "DQN: no double targets, no dueling head, no masks (same per-leg networks)"
dueling: false
double_q: false
use_masking: false
