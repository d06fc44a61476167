solver:
  dt: 0
