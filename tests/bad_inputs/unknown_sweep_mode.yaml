case: ../../configs/paper.yaml
sweep:
  mode: random
  params:
    cable.length: [12, 13]
