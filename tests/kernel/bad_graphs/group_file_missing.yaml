# expect-line: 4
# expect: group file not found, nowhere.yaml
modules:
  g: {graph: nowhere.yaml}
