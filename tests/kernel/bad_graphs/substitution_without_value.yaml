# expect-line: 4
# expect: '${gain}' has no value, parameter 'gain'
modules:
  s: {class: Scale, params: {factor: "${gain}"}}
  c: {class: Constant}
connections: [{from: c.y, to: s.x}]
