# expect-line: 7
# expect: no such module 'scal', did you mean 'scale'
modules:
  c: {class: Constant}
  scale: {class: Scale}
connections:
  - {from: c.y, to: scal.x}
