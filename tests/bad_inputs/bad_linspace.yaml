case: ../../configs/paper.yaml
sweep:
  params:
    current.velocity: {linspace: [0.1, 0.2]}
