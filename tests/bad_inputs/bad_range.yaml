case: ../../configs/paper.yaml
sweep:
  params:
    current.velocity: {range: [0.1, 0.2, -0.1]}
