# unit mistake: 20 mm written as 20 (the field is in m)
cable:
  diameter: 20
