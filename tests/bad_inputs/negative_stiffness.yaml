cable:
  axial_stiffness: -1.0e7
