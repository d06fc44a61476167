mooring:
  anchors: []
