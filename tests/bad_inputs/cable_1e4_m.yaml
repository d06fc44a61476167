cable:
  length: 1.0e4
