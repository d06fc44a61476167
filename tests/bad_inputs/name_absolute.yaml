name: /tmp/moorsweep-escape
case: ../../configs/paper.yaml
sweep:
  params:
    cable.length: [12, 13]
