cable: 12
