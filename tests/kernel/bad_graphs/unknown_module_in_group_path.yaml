# expect-line: 7
# expect: no such module 'g.cc', did you mean 'g.c'
modules:
  g: {graph: parts/inner.yaml}
  s: {class: Scale}
connections:
  - {from: g.cc.y, to: s.x}
