case: ../../configs/paper.yaml
sweep:
  params:
    cable.length: {range: [0, 1.0e12, 1]}
