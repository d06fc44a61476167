case: ../../configs/paper.yaml
sweep:
  params:
    cable.lenth: [12, 13]
