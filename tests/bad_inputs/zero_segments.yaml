cable:
  segments: 0
