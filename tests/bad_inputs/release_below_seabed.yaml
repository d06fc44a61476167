auv:
  release: [0, -20]
