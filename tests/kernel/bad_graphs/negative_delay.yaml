# expect-line: 7
# expect: delay must be a non-negative integer, -1
modules:
  c: {class: Constant}
  s: {class: Scale}
connections:
  - {from: c.y, to: s.x, delay: -1}
