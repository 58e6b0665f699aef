# expect-line: 9
# expect: input 's.x' is connected twice, first at
modules:
  a: {class: Constant}
  b: {class: Constant}
  s: {class: Scale}
connections:
  - {from: a.y, to: s.x}
  - {from: b.y, to: s.x}
