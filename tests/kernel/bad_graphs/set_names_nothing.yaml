# args: --set noize.std=2
# expect-where: --set
# expect: --set noize.std, no module or group named 'noize', did you mean 'noise'
modules:
  noise: {class: Noise}
