# expect-line: 4
# expect: includes itself, group_includes_itself.yaml -> group_includes_itself.yaml
modules:
  g: {graph: group_includes_itself.yaml}
