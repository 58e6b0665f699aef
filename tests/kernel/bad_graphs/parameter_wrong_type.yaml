# expect-line: 4
# expect: module 's' (Scale), parameter 'factor' expects a number, got 'abc'
modules:
  s: {class: Scale, params: {factor: abc}}
  c: {class: Constant}
connections: [{from: c.y, to: s.x}]
