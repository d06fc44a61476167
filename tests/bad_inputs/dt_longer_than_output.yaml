solver:
  dt: 0.5
