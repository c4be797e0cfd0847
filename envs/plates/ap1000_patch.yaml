# AP1000-like (Delta-125 steam generator) tube plate, 16 x 16-hole training patch.
# Units: mm. Public figures: tube OD 17.48 mm (0.688"), wall 1.016 mm (0.040"), triangular
# pitch 24.89 mm (0.980"); hole = tube bore = 17.48 - 2 * 1.016 = 15.45 mm.
# Rows are lines of holes 24.89 * sqrt(3) / 2 = 21.56 mm apart; odd rows are shifted right by
# half a pitch. Hole (row 0, column 0) sits at the plate origin.
name: ap1000_patch
description: AP1000-like triangular tube plate, 16 x 16 training patch
lattice:
  kind: triangular
  pitch: 24.89
hole_diameter: 15.45
tube_od: 17.48
outline:
  kind: patch
  rows: 16
  columns: 16
