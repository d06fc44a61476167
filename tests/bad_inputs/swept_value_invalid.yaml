case: ../../configs/paper.yaml
sweep:
  params:
    cable.segments: [10, -1]
