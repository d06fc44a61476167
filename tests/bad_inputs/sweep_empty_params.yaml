case: ../../configs/paper.yaml
sweep:
  params: {}
