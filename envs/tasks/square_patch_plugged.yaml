# The default task (square_patch.yaml) with random plugging redrawn at every reset.
# Units: mm and rad. The robot's four feet span about 400 x 360 mm (15 x 13 pitches), so the
# 16 x 16-hole plate patch leaves the base almost no room; this task therefore defines its own
# 28-row x 36-column patch inline (960 x 741 mm), with the CPR1000 figures of
# envs/plates/cpr1000_patch.yaml. Goals lie 110-300 mm (4-11 pitches) roughly ahead of the
# base: a few gait cycles, which a masked DQN learns within minutes.
name: square_patch_plugged
description: CPR1000-like square patch with 4 % clustered plugging redrawn per episode
plate:
  name: cpr1000_task_patch
  description: CPR1000-like square tube plate, 28 x 36 training patch
  lattice: {kind: square, pitch: 27.43}
  hole_diameter: 16.87
  tube_od: 19.05
  outline: {kind: patch, rows: 28, columns: 36}
robot: envs/robots/spibot.yaml
base_yaw_rad: 0.0
start_goal:
  distance_mm: [110.0, 300.0]
  direction_rad: [-0.5, 0.5]
  start_region: [230.0, 250.0, 520.0, 490.0]
plugging:
  fraction: 0.04
  mode: clustered
  cluster_radius_mm: 45.0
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
evaluation:
  count: 20
  seed: 2002
