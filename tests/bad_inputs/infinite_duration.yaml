solver:
  duration: .inf
