image: station.pgm
resolution: 1
colour: red
