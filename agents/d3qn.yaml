# D3QN: MD3QN without masks (the paper's baseline); invalid actions end the episode.
# Shared hyperparameters: agents/base/dqn_family.yaml; this file sets only what differs.
base: dqn_family
description: "D3QN: MD3QN without masks (the paper's baseline); invalid actions end the episode"
dueling: true
double_q: true
use_masking: false
