# CPR1000-like training patch (see cpr1000_patch.yaml) with 5 % of its holes plugged in
# clusters, as after local tube damage. Units: mm. Seeded: the same file gives the same plate.
# 256 holes * 0.05 -> 13 plugged holes around 2 random centres, Gaussian spread 45 mm.
name: cpr1000_patch_plugged
description: CPR1000-like square patch, 5 % clustered plugging (seed 3)
lattice:
  kind: square
  pitch: 27.43
hole_diameter: 16.87
tube_od: 19.05
outline:
  kind: patch
  rows: 16
  columns: 16
plugging:
  kind: random
  fraction: 0.05
  mode: clustered
  seed: 3
  n_clusters: 2
  cluster_radius: 45.0
