# expect-line: 4
# expect: invalid instance name 'a\n'
modules:
  "a\n": {class: Counter}
