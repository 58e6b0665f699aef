# args: --set n.std=.inf
# expect-where: --set
# expect: parameter 'std' must be a finite number (it has a range), inf
modules:
  n: {class: Noise}
