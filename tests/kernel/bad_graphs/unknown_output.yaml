# expect-line: 7
# expect: unknown output 'yy' of module 'c' (Constant), did you mean 'y'
modules:
  c: {class: Constant}
  s: {class: Scale}
connections:
  - {from: c.yy, to: s.x}
