{image: station.pgm, resolution: 2, mode: raw, origin: [1, 2, 3]}
