crowd:
  moving: yes
  update_period_steps: 1.5
