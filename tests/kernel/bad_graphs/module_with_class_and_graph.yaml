# expect-line: 4
# expect: module 'a', both 'class' and 'graph'
modules:
  a: {class: Constant, graph: parts/inner.yaml}
