# Inspection-path legs on a full sheet: AP1000-like triangular hot half (about 10,025 holes).
# Units: mm and rad. An inspection path of 1-3 m with two or more turns is split into straight
# legs with a turn in place at each corner (tubeclimb/planners/turn_in_place.py); at a corner
# the base turns to a lattice direction or keeps its yaw and walks the leg sideways, so a leg
# runs in any direction relative to the base. By the lattice symmetry (docs/headings.md) the
# policy trained at yaw 0 serves every lattice-direction heading, so one task at yaw 0 covers
# them: starts anywhere on the sheet (plugged holes and keep-outs excluded), goals 150-600 mm
# away in any direction relative to the base.
name: ap1000_hot_legs
description: AP1000-like triangular hot half (about 10,025 holes), inspection-path legs 150-600 mm in any direction
plate: envs/plates/ap1000_hot.yaml
robot: envs/robots/spibot.yaml
base_yaw_rad: 0.0
start_goal:
  distance_mm: [150.0, 600.0]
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
  max_steps: 250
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
  seed: 6006
