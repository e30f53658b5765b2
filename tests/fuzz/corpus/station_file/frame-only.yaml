wifi:
  origin_x_m: 12.0
  origin_y_m: -3.5
  rotation_rad: 1.5708
