cable:
  length: 12
   segments: 20
