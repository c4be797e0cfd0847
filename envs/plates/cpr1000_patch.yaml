# CPR1000-like (M310 / 55/19B steam generator) tube plate, 16 x 16-hole training patch.
# Units: mm. Public figures: tube OD 19.05 mm (3/4"), wall 1.09 mm, square pitch 27.43 mm.
# A hole is a tube end, so its diameter is the tube bore: 19.05 - 2 * 1.09 = 16.87 mm.
# Hole (row 0, column 0) sits at the plate origin; rows run along +y, columns along +x.
name: cpr1000_patch
description: CPR1000-like square tube plate, 16 x 16 training patch
lattice:
  kind: square
  pitch: 27.43
hole_diameter: 16.87
tube_od: 19.05
outline:
  kind: patch
  rows: 16
  columns: 16
