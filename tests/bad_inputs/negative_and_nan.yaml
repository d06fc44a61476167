cable:
  length: -5
current:
  velocity: .nan
