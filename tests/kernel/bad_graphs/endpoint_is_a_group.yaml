# expect-line: 7
# expect: a group, not a module
modules:
  g: {graph: parts/inner.yaml}
  s: {class: Scale}
connections:
  - {from: g.y, to: s.x}
