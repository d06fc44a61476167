analysis:
  window: [600, 500]
