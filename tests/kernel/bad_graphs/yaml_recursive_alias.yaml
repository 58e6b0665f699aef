# expect-line: 4
# expect: a YAML alias refers to a node that contains it
modules:
  c: {class: Constant, params: {value: &v [1, *v]}}
