# expect-line: 5
# expect: duplicate instance name 'c2'
modules:
  c2: {class: Constant}
  c: {class: Constant, count: 2}
