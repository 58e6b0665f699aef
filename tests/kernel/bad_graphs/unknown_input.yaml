# expect-line: 7
# expect: unknown input 'z' of module 's' (Scale)
modules:
  c: {class: Constant}
  s: {class: Scale}
connections:
  - {from: c.y, to: s.z}
