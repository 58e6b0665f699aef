# expect: zero-delay cycle, a -> b -> a, delay: 1
# expect-line: 8
modules:
  a: {class: Scale}
  b: {class: Scale}
connections:
  - {from: a.y, to: b.x}
  - {from: b.y, to: a.x}
