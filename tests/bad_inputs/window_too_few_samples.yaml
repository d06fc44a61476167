solver:
  duration: 5.0
