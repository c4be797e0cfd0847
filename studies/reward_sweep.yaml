# Issue 10, item 6: which reward weights make MD3QN's gaits go the paper's way against D3QN's
# (overall score higher, strides shorter, stability rate higher). One task variant of `tiny` per
# setting of the progress weight and of the two centroid (stability) weights; each variant is
# written into <study>/tasks/<name>.yaml and checked like any task file. Budgets as the quick
# study (3000 steps, 3 seeds, the DQN family's faster exploration); no held-out evaluations.
# Centroid weights of 0.2 and more: in a first run of this sweep the unmasked D3QN learned to end
# every episode on an invalid first action (return -invalid_action_penalty = -1, cheaper than
# walking early in training); tiny_p1_c0.2_inv5 raises that penalty to 5 to test that exit.
# Run: tubeclimb ablate studies/reward_sweep.yaml --workers 2
# Report: tubeclimb report runs/studies/reward_sweep --markdown docs/reward_sweep.md
name: reward_sweep
description: MD3QN against D3QN on tiny under 7 settings of the progress and stability (centroid) reward weights, 3 seeds, 3000 steps
notes:
  - "Each task `tiny_p<progress>_c<centroid>` is `envs/tasks/tiny.yaml` with reward.progress_weight
    = <progress> and reward.centroid_base_weight = reward.centroid_line_weight = <centroid>
    (`tiny` itself: 1 and 0.05); `_inv5`: reward.invalid_action_penalty = 5 (tiny: 1). Scores
    are comparable within a task (one reward), not across. The quick study: [results.md](results.md)."
agents:
  - {name: d3qn, set: &fast {epsilon_decay: 0.999, learning_starts: 300, learning_rate: 2.0e-3}}
  - {name: md3qn, set: *fast}
tasks:
  - {name: tiny_p1_c0.05, task: tiny, set: {reward.progress_weight: 1.0, reward.centroid_base_weight: 0.05, reward.centroid_line_weight: 0.05}}
  - {name: tiny_p0.5_c0.05, task: tiny, set: {reward.progress_weight: 0.5, reward.centroid_base_weight: 0.05, reward.centroid_line_weight: 0.05}}
  - {name: tiny_p2_c0.05, task: tiny, set: {reward.progress_weight: 2.0, reward.centroid_base_weight: 0.05, reward.centroid_line_weight: 0.05}}
  - {name: tiny_p1_c0.1, task: tiny, set: {reward.progress_weight: 1.0, reward.centroid_base_weight: 0.1, reward.centroid_line_weight: 0.1}}
  - {name: tiny_p1_c0.2, task: tiny, set: {reward.progress_weight: 1.0, reward.centroid_base_weight: 0.2, reward.centroid_line_weight: 0.2}}
  - {name: tiny_p1_c0.2_inv5, task: tiny, set: {reward.progress_weight: 1.0, reward.centroid_base_weight: 0.2, reward.centroid_line_weight: 0.2, reward.invalid_action_penalty: 5.0}}
  - {name: tiny_p0.5_c1, task: tiny, set: {reward.progress_weight: 0.5, reward.centroid_base_weight: 1.0, reward.centroid_line_weight: 1.0}}
seeds: [0, 1, 2]
budgets:
  default: 3000
set:
  eval_freq: 500
  checkpoint_freq: 1000
