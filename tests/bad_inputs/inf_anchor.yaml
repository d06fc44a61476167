mooring:
  anchors: [[.inf, -8], [8, -8]]
