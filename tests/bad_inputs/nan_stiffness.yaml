cable:
  axial_stiffness: .nan
