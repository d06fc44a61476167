cable:
  segments: 20.5
