image: [station.pgm
resolution: 1
