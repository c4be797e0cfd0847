# CPR1000-like hot half (see cpr1000_hot.yaml) with a utility-style plugging map and two
# keep-out zones. Units: mm.
# - Plugging map: envs/plugging/cpr1000_hot_sample.csv (synthetic sample; rows and columns as
#   the plate's (row, column) addresses; plugged tubes concentrate near the periphery and the
#   divider lane, as on real sheets).
# - Keep-outs: a 120 mm-radius circle where an inspection device is parked, and a rectangle at
#   the lane edge (e.g. a fixture over the first rows).
name: cpr1000_hot_mapped
description: CPR1000-like hot half with a plugging map and keep-out zones
lattice:
  kind: square
  pitch: 27.43
hole_diameter: 16.87
tube_od: 19.05
outline:
  kind: sg_disk
  radius: 1515.0
  lane_width: 60.0
  half: hot
  rim_width: 40.0
plugging:
  kind: map
  csv: ../plugging/cpr1000_hot_sample.csv
keepouts:
  - kind: circle
    center: [411.45, 713.18]
    radius: 120.0
  - kind: rect
    xmin: -420.0
    ymin: 30.0
    xmax: -250.0
    ymax: 100.0
