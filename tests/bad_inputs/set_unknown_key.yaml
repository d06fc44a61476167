case: ../../configs/paper.yaml
set:
  cable.lenght: 13
sweep:
  params:
    current.velocity: [0.05, 0.06]
