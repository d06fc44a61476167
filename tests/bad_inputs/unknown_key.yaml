cable:
  lenght: 12
