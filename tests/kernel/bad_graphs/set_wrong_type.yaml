# args: --set noise.std=abc
# expect-where: --set
# expect: parameter 'std' expects a number, got 'abc', --set noise.std
modules:
  noise: {class: Noise}
