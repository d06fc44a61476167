current:
  velocity: -0.1
