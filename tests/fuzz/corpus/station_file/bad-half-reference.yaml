wifi:
  ref_lat_deg: 41.9
