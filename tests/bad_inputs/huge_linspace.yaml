# 10^9 values would take minutes and gigabytes to expand
case: ../../configs/paper.yaml
sweep:
  params:
    current.velocity: {linspace: [0.05, 0.1, 1000000000]}
