case: no_such_case.yaml
sweep:
  params:
    cable.length: [12, 13]
