# The full comparison of issue 10: every agent of the paper's ablation, masked PPO and the
# search planners, on the three training tasks, 5 seeds, each agent's own 80 000-step budget.
# Run: make ablate (tubeclimb ablate studies/full.yaml --workers 2); report: make report.
# Expected run time: see docs/results.md ("Run time") and the README's Study section.
name: full
description: DQN family ablation, MaskablePPO and search planners, 3 tasks x 5 seeds
agents:
  - dqn
  - double_dqn
  - dueling_dqn
  - d3qn                                           # MD3QN without masks (the paper's baseline)
  - md3qn
  - {name: md3qn_shared, agent: md3qn, set: {per_leg: false, leg_batches: false}}  # one network
  - maskable_ppo
  - {name: exact, planner: exact}
  - {name: greedy, planner: greedy}
tasks: [square_patch, triangular_patch, square_patch_plugged]
seeds: [0, 1, 2, 3, 4]
budgets:
  default: 80000
heldout:
  eval_seeds: [9001]            # other start-goal cases of the training task
  plugging: [0.0, 0.05, 0.10, 0.20]
  plugging_mode: uniform
  tasks: [sg_half]              # the sheet-scale task
