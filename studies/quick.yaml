# make ablate-quick: the whole pipeline of studies/full.yaml, small enough for well under 20
# minutes on a shared 2-core machine: the tiny task, 3 seeds, 3000-step budgets, the agents that
# the MD3QN-against-D3QN question needs plus one shared-network variant, masked PPO and both
# search planners (exact A*, greedy), and shortened held-out evaluations (5 cases each). The
# exact search of a held-out case gets 5000 nodes / 10 s instead of 50 000 / 30 s: sg_half's
# goals (0.3-1.2 m) exhaust either budget, and a case that does is reported as such (the
# budget_exhausted_rate column; the exact planner fails it), never as solved.
name: quick
description: tiny task, 3 seeds, 3000 steps; DQN, D3QN, MD3QN, shared MD3QN, MaskablePPO, exact and greedy search
notes:
  - "The reward-weight sweep of MD3QN against D3QN (which weights give the paper's directions):
    [reward_sweep.md](reward_sweep.md), from `tubeclimb ablate studies/reward_sweep.yaml
    --workers 2` and `tubeclimb report runs/studies/reward_sweep --markdown docs/reward_sweep.md`."
# The DQN family explores for 10 000 steps by default; a 3000-step run needs a faster decay.
agents:
  - {name: dqn, set: &fast {epsilon_decay: 0.999, learning_starts: 300, learning_rate: 2.0e-3}}
  - {name: d3qn, set: *fast}
  - {name: md3qn, set: *fast}
  - {name: md3qn_shared, agent: md3qn, set: {<<: *fast, per_leg: false, leg_batches: false}}
  - {name: maskable_ppo, set: {n_steps: 256}}
  - {name: exact, planner: exact}
  - {name: greedy, planner: greedy}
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
  node_budget: 5000
  time_budget_s: 10.0
