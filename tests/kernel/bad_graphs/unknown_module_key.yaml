# expect-line: 4
# expect: unknown key 'parms', did you mean 'params'
modules:
  a: {class: Constant, parms: {value: 1}}
