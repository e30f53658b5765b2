image: station.pgm
resolution: 1
origin: [1, 2]
