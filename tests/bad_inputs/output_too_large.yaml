# 2e7 cable snapshots of 2 x 21 nodes: ~20 GiB of arrays
solver:
  duration: 1.0e6
  snapshot_dt: 0.05
