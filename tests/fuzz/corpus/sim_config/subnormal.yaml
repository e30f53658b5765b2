cleaning:
  clean_threshold: 4.9406564584124654e-324
