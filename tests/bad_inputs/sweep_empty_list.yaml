case: ../../configs/paper.yaml
sweep:
  params:
    cable.length: []
