# expect-line: 4
# expect: unknown module class 'Constnt', did you mean 'Constant'
modules:
  a: {class: Constnt}
