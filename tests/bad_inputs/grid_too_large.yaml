case: ../../configs/paper.yaml
sweep:
  params:
    current.velocity: {linspace: [0.03, 0.12, 1000]}
    cable.length: {linspace: [11.5, 17.0, 1000]}
