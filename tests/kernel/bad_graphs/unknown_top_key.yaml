# expect-line: 3
# expect: unknown key 'modles', did you mean 'modules'
modles:
  a: {class: Constant}
