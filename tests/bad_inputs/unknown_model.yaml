hydro:
  model: cfd
