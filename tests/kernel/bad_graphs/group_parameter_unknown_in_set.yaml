# args: --set g.gian=3
# expect-where: --set
# expect: --set g.gian, group 'g' has no parameter 'gian'
modules:
  g: {graph: parts/inner.yaml}
