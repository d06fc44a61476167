solver:
  duration: 100
analysis:
  window: [50, 200]
