case: ../../configs/paper.yaml
sweeep:
  params:
    cable.length: [12, 13]
