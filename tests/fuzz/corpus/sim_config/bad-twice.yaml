episode:
  max_steps: 10
episode:
  max_steps: 20
