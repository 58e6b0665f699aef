# expect-line: 5
# expect: parameter 'distribution' must be one of, 'gaussian', 'cauchy'
modules:
  n: {class: Noise, params:
      {distribution: cauchy}}
