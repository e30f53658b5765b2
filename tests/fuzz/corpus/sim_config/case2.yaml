clusters:
  count: 300
crowd:
  moving: true
spreading: {period_steps: 4}
