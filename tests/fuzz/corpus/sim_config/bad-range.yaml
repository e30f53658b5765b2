spreading:
  sigma_cells: -1
