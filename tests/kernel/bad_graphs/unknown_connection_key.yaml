# expect-line: 7
# expect: unknown key 'dealy' in connection, did you mean 'delay'
modules:
  c: {class: Constant}
  s: {class: Scale}
connections:
  - {from: c.y, to: s.x, dealy: 1}
