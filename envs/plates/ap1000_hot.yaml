# AP1000-like tube sheet, hot-leg half (y > 0). Units: mm.
# Public figures: about 10,025 U-tubes (so about 10,025 tube ends per half), OD 17.48 mm, wall
# 1.016 mm, triangular pitch 24.89 mm; hole = tube bore = 15.45 mm.
# The tube-field radius R = 1872 mm gives 10,029 holes per half. The divider lane (50 mm: no
# hole centre with |y| <= 25 mm) removes the rows y = 0 and y = +-21.56 mm; illustrative.
name: ap1000_hot
description: AP1000-like triangular tube sheet, hot half (about 10,025 holes)
lattice:
  kind: triangular
  pitch: 24.89
hole_diameter: 15.45
tube_od: 17.48
outline:
  kind: sg_disk
  radius: 1872.0
  lane_width: 50.0
  half: hot
  rim_width: 40.0
