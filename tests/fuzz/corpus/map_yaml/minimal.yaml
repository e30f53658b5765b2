image: station.pgm
resolution: 0.05
