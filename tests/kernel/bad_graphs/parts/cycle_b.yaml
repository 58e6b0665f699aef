modules:
  a: {graph: cycle_a.yaml}
