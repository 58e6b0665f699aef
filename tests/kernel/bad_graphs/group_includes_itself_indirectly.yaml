# expect-line: 2
# expect-file: parts/cycle_b.yaml
# expect: includes itself, cycle_a.yaml -> cycle_b.yaml -> cycle_a.yaml
modules:
  g: {graph: parts/cycle_a.yaml}
