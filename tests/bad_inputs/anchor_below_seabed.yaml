mooring:
  anchors: [[-8, -9], [8, -8]]
