image: station.pgm
resolution: .nan
