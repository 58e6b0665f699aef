# expect-line: 6
# expect: 'count' of module 'c', integer, 2.5
params:
  n: 2.5
modules:
  c: {class: Constant, count: "${n}"}
