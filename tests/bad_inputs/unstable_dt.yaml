solver:
  integrator: explicit
  dt: 0.01
