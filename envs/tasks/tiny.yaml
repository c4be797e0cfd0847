# Tiny task for CI: a small CPR1000-like patch (20 rows x 24 columns, 631 x 521 mm), starts in
# a small region and goals 55-85 mm (2-3 pitches) straight ahead, so that a short training run
# learns it in well under a minute. Units: mm and rad.
name: tiny
description: CI-sized CPR1000-like patch, goals 2-3 pitches ahead
plate:
  name: cpr1000_tiny_patch
  description: CPR1000-like square tube plate, 20 x 24 patch
  lattice: {kind: square, pitch: 27.43}
  hole_diameter: 16.87
  tube_od: 19.05
  outline: {kind: patch, rows: 20, columns: 24}
robot: envs/robots/spibot.yaml
base_yaw_rad: 0.0
start_goal:
  distance_mm: [55.0, 85.0]
  direction_rad: [-0.2, 0.2]
  start_region: [280.0, 240.0, 330.0, 280.0]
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
  max_steps: 30
  oscillation_window: 8
  oscillation_min_progress_mm: 5.0
  swing_backtrack: true
base_motion:
  search_radius_mm: 20.0
  search_step_mm: 4.0
  trajectory_step_mm: 10.0
  margin_mm: 0.0
  max_offset_mm: 27.0
evaluation:
  count: 10
  seed: 7
