# make ablate-quick: the whole pipeline of studies/full.yaml, small enough for about 20 minutes
# on a shared 2-core machine: the tiny task, 3 seeds, 3000-step budgets, the agents that the
# MD3QN-against-D3QN question needs plus one shared-network variant and masked PPO, and
# shortened held-out evaluations (5 cases each). No planners: the committed docs/results/ come
# from this file as it was run before the planners existed; add {name: greedy, planner: greedy}
# (and exact) here and run it again to include them.
name: quick
description: tiny task, 3 seeds, 3000 steps; DQN, D3QN, MD3QN, shared MD3QN, MaskablePPO
# The DQN family explores for 10 000 steps by default; a 3000-step run needs a faster decay.
agents:
  - {name: dqn, set: &fast {epsilon_decay: 0.999, learning_starts: 300, learning_rate: 2.0e-3}}
  - {name: d3qn, set: *fast}
  - {name: md3qn, set: *fast}
  - {name: md3qn_shared, agent: md3qn, set: {<<: *fast, per_leg: false, leg_batches: false}}
  - {name: maskable_ppo, set: {n_steps: 256}}
tasks: [tiny]
seeds: [0, 1, 2]
budgets:
  default: 3000
set:
  eval_freq: 500
  checkpoint_freq: 1000
heldout:
  eval_seeds: [9001]
  plugging: [0.0, 0.05, 0.10, 0.20]
  tasks: [sg_half]
  episodes: 5
