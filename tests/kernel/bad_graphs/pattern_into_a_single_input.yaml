# expect-line: 7
# expect: matches 3 outputs, input 's.x' (Scale), not a multiple input
modules:
  c: {class: Constant, count: 3}
  s: {class: Scale}
connections:
  - {from: "c*.y", to: s.x}
