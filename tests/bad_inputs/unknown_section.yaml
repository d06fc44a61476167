cabel:
  length: 12
