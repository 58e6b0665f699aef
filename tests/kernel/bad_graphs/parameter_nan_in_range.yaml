# expect-line: 4
# expect: module 'n' (Noise), parameter 'std' must be a finite number (it has a range), nan
modules:
  n: {class: Noise, params: {std: .nan}}
