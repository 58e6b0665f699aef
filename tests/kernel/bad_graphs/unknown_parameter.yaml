# expect-line: 4
# expect: module 'n' (Noise) has no parameter 'sdt', did you mean 'std'
modules:
  n: {class: Noise, params: {sdt: 1}}
