params: {v: 1.0}
modules:
  c: {class: Constant, params: {value: "${v}"}}
