# Full SG tube sheet: the CPR1000-like hot half (about 4,640 holes, envs/plates/cpr1000_hot.yaml).
# Units: mm and rad. Starts anywhere on the sheet, goals 0.3-1.2 m away in any direction relative
# to the base heading: the deployment-sized case (long episodes).
name: sg_half
description: CPR1000-like full hot half, goals 0.3-1.2 m away in any direction
plate: envs/plates/cpr1000_hot.yaml
robot: envs/robots/spibot.yaml
base_yaw_rad: 0.0
start_goal:
  distance_mm: [300.0, 1200.0]
  direction_rad: [-3.141592653589793, 3.141592653589793]
stability_threshold_mm: 5.0
stable_margin_mm: 15.0
reward:
  step_penalty: 0.1
  progress_weight: 1.0
  centroid_base_weight: 0.05
  centroid_line_weight: 0.05
  success_reward: 2.0
  failure_penalty: 1.0
  invalid_action_penalty: 1.0
termination:
  success_tolerance_mm: 10.0
  max_steps: 400
  oscillation_window: 12
  oscillation_min_progress_mm: 5.0
  swing_backtrack: true
base_motion:
  search_radius_mm: 20.0
  search_step_mm: 4.0
  trajectory_step_mm: 10.0
  margin_mm: 0.0
  max_offset_mm: 27.0
evaluation:
  count: 20
  seed: 4004
