# expect-line: 8
# expect: shape mismatch, 'c.y' has shape (2,), 't.x' expects (3,)
plugins: [../plugins/kernel_modules.py]
modules:
  c: {class: Constant, params: {value: [1, 2]}}
  t: {class: TakesThree}
connections:
  - {from: c.y, to: t.x}
