# expect-line: 4
# expect: invalid YAML, column
modules:
  a: {class: Constant, params: {value: [1, 2}}
