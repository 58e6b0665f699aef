# expect-line: 4
# expect: invalid YAML: unsupported type tag:yaml.org,2002:binary
modules:
  c: {class: Constant, params: {value: !!binary aGVsbG8=}}
