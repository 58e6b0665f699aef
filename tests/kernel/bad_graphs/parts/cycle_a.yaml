modules:
  b: {graph: cycle_b.yaml}
