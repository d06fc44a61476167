cable:
  length: 0
