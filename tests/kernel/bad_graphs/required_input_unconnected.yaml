# expect-line: 4
# expect: input 'x' of module 's' (Scale) is not connected
modules:
  s: {class: Scale}
