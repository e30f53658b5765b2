# The WiFi side of Roma Termini (railsan-wifi): how the WiFi positioning frame sits on the map,
# and the places the simulated crowd goes to. Coordinates are metres in the map frame (ROS
# map_server: x east from the lower-left corner, y north); one cell is 1 m, so row r is y = 99.5 - r.
# The positions are approximate, like the map (README.md).
wifi:
  origin_x_m: 0.0      # where the WiFi system's (0, 0) falls on the map
  origin_y_m: 0.0
  rotation_rad: 0.0    # its x axis against the map's
  ref_lat_deg: 41.9009 # the map origin in latitude/longitude, for recordings in lat/lng
  ref_lng_deg: 12.5002
# The trains of the simulated crowd (a path relative to this file): a synthetic day, see its header.
timetable: timetable.csv
places:
  # Entrances: the main hall (bottom centre), the two metro stairs, the side doors.
  - {kind: entrance, x_m: 83.5, y_m: 2.5, weight: 4}
  - {kind: entrance, x_m: 36.5, y_m: 40.5, weight: 2}
  - {kind: entrance, x_m: 136.5, y_m: 40.5, weight: 2}
  - {kind: entrance, x_m: 2.5, y_m: 69.5, weight: 1}
  - {kind: entrance, x_m: 169.5, y_m: 69.5, weight: 1}
  # The gate in front of every platform (row 10).
  - {kind: gate, x_m: 6.5, y_m: 89.5}
  - {kind: gate, x_m: 14.5, y_m: 89.5}
  - {kind: gate, x_m: 22.5, y_m: 89.5}
  - {kind: gate, x_m: 30.5, y_m: 89.5}
  - {kind: gate, x_m: 38.5, y_m: 89.5}
  - {kind: gate, x_m: 46.5, y_m: 89.5}
  - {kind: gate, x_m: 54.5, y_m: 89.5}
  - {kind: gate, x_m: 62.5, y_m: 89.5}
  - {kind: gate, x_m: 70.5, y_m: 89.5}
  - {kind: gate, x_m: 78.5, y_m: 89.5}
  - {kind: gate, x_m: 86.5, y_m: 89.5}
  - {kind: gate, x_m: 94.5, y_m: 89.5}
  - {kind: gate, x_m: 102.5, y_m: 89.5}
  - {kind: gate, x_m: 110.5, y_m: 89.5}
  - {kind: gate, x_m: 118.5, y_m: 89.5}
  - {kind: gate, x_m: 126.5, y_m: 89.5}
  - {kind: gate, x_m: 134.5, y_m: 89.5}
  - {kind: gate, x_m: 142.5, y_m: 89.5}
  - {kind: gate, x_m: 150.5, y_m: 89.5}
  - {kind: gate, x_m: 158.5, y_m: 89.5}
  - {kind: gate, x_m: 166.5, y_m: 89.5}
  # Ticket offices along the left wall.
  - {kind: ticket, x_m: 10.5, y_m: 57.5}
  - {kind: ticket, x_m: 10.5, y_m: 49.5}
  - {kind: ticket, x_m: 10.5, y_m: 41.5}
  # The departures board in the middle of the concourse.
  - {kind: board, x_m: 86.5, y_m: 69.5, weight: 1}
  # Shop fronts in the gallery, on both sides of the main passage.
  - {kind: shop, x_m: 14.5, y_m: 24.5}
  - {kind: shop, x_m: 14.5, y_m: 16.5}
  - {kind: shop, x_m: 36.5, y_m: 24.5}
  - {kind: shop, x_m: 36.5, y_m: 16.5}
  - {kind: shop, x_m: 58.5, y_m: 24.5}
  - {kind: shop, x_m: 58.5, y_m: 16.5}
  - {kind: shop, x_m: 124.5, y_m: 24.5}
  - {kind: shop, x_m: 124.5, y_m: 16.5}
  - {kind: shop, x_m: 146.5, y_m: 24.5}
  - {kind: shop, x_m: 146.5, y_m: 16.5}
