# MD3QN (Mask-D3QN): the paper's gait planner: dueling, double, masked, one network per leg.
# Shared hyperparameters: agents/base/dqn_family.yaml; this file sets only what differs.
base: dqn_family
description: "MD3QN (Mask-D3QN): the paper's gait planner: dueling, double, masked, one network per leg"
dueling: true
double_q: true
use_masking: true
