# expect-line: 4
# expect: parameter 'std' must be >= 0.0, -1
modules:
  n: {class: Noise, params: {std: -1}}
