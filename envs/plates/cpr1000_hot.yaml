# CPR1000-like tube sheet, hot-leg half (y > 0). Units: mm.
# Public figures: 4,640 U-tubes (9,280 tube ends), OD 19.05 mm, wall 1.09 mm, square pitch
# 27.43 mm; hole = tube bore = 19.05 - 2 * 1.09 = 16.87 mm.
# The tube-field radius is chosen so that the full disk holds about 9,300 holes: R = 1515 mm
# gives 4,638 holes per half (9,276 in all). The divider lane (60 mm: no hole centre with
# |y| <= 30 mm) removes the lattice rows y = 0 and y = +-27.43 mm, so the innermost rows are
# 109.7 mm apart; the lane width is illustrative, not a vendor figure.
name: cpr1000_hot
description: CPR1000-like square tube sheet, hot half (about 4,640 holes)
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
