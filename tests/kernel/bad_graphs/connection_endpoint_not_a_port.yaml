# expect-line: 7
# expect: connection 'to' must be INSTANCE.PORT, got 's'
modules:
  c: {class: Constant}
  s: {class: Scale}
connections:
  - {from: c.y, to: s}
