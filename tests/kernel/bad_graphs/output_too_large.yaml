# expect-line: 4
# expect: module 'n' (Noise), output 'y', GiB, check the parameters
modules:
  n: {class: Noise, params: {size: 1000000000000}}
