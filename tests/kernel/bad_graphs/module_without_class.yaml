# expect-line: 4
# expect: module 'a', neither 'class' nor 'graph'
modules:
  a: {params: {value: 1}}
