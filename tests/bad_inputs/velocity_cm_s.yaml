# unit mistake: 8.09 cm/s written as 8.09 (the field is in m/s)
current:
  velocity: 8.09
