places:
  - {kind: gate, x_m: -5, y_m: 1}
  - {kind: lounge, x_m: 1, y_m: 1}
