# expect-line: 5
# expect: duplicate key 'a'
modules:
  a: {class: Constant}
  a: {class: Scale}
