case: ../../configs/paper.yaml
sweep:
  mode: zip
  params:
    current.velocity: [0.1, 0.2]
    cable.length: [12]
