# 7e11 time steps: would never finish
solver:
  dt: 1.0e-9
