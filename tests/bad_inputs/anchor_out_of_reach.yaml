mooring:
  anchors: [[-30, -8], [8, -8]]
