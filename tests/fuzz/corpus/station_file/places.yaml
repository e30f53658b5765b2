timetable: ../x.csv
places:
  - {kind: entrance, x_m: 83.5, y_m: 2.5, weight: 4}
  - {kind: gate, x_m: 6.5, y_m: 89.5}
