image: station.pgm
resolution: 0.5
origin: [-12.5, 3.25, 1.5707963]
negate: 1
mode: scale
free_thresh: 0.1
occupied_thresh: 0.9
