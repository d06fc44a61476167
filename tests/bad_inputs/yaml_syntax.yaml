cable: [1, 2
