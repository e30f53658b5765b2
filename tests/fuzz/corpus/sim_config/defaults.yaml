clusters:
  probability: 0.02
  count: 0
  peak: 1
  sigma_cells: 1.25
  radius_cells: 5
spreading:
  sigma_cells: 0.9
  period_steps: 2
cleaning:
  footprint_radius_cells: 1
  penalty: -2
  clean_threshold: 0.05
episode:
  goal_clean_fraction: 0.98
  max_steps: 400
crowd:
  moving: false
  update_period_steps: 15
  max_reduction: 0.3
  speed_cells_per_step: 0.5
  turn_probability: 0.1
  deposit_per_person: 0.005
  sigma_cells: 1
  radius_cells: 3
  max_people: 10
  start_probability: 0.02
