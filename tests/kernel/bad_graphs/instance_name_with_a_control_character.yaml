# expect-line: 4
# expect: invalid instance name 'b\x07'
modules:
  "b\a": {class: Counter}
