# expect-line: 8
# expect: dtype mismatch, 'c.y' is float64, 't.x' expects uint8
plugins: [../plugins/kernel_modules.py]
modules:
  c: {class: Constant, params: {value: [1, 2, 3]}}
  t: {class: TakesThree}
connections:
  - {from: c.y, to: t.x}
