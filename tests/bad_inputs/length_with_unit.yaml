# unit written into the value
cable:
  length: 12 m
