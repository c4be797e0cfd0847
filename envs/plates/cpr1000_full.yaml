# CPR1000-like tube sheet, both halves (hot y > 0 and cold y < 0): 9,276 holes, the full-size
# case of the plate benchmark. Units: mm. Figures as in cpr1000_hot.yaml.
name: cpr1000_full
description: CPR1000-like square tube sheet, both halves (about 9,300 holes)
lattice:
  kind: square
  pitch: 27.43
hole_diameter: 16.87
tube_od: 19.05
outline:
  kind: sg_disk
  radius: 1515.0
  lane_width: 60.0
  half: both
  rim_width: 40.0
