# AP1000-like triangular plate (24.89 mm pitch, rows 21.56 mm apart), training patch.
# Units: mm and rad. Like square_patch, the task defines a patch big enough for the robot's
# 400 x 360 mm stance: 36 rows x 40 columns (983 x 755 mm), AP1000 figures as in
# envs/plates/ap1000_patch.yaml. Goals 110-300 mm roughly ahead.
name: triangular_patch
description: AP1000-like triangular patch, goals 110-300 mm ahead
plate:
  name: ap1000_task_patch
  description: AP1000-like triangular tube plate, 36 x 40 training patch
  lattice: {kind: triangular, pitch: 24.89}
  hole_diameter: 15.45
  tube_od: 17.48
  outline: {kind: patch, rows: 36, columns: 40}
robot: envs/robots/spibot.yaml
base_yaw_rad: 0.0
start_goal:
  distance_mm: [110.0, 300.0]
  direction_rad: [-0.5, 0.5]
  start_region: [250.0, 250.0, 520.0, 500.0]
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
  max_steps: 80
  oscillation_window: 8
  oscillation_min_progress_mm: 5.0
  swing_backtrack: true
base_motion:
  search_radius_mm: 20.0
  search_step_mm: 4.0
  trajectory_step_mm: 10.0
  margin_mm: 0.0
  max_offset_mm: 25.0
evaluation:
  count: 20
  seed: 3003
