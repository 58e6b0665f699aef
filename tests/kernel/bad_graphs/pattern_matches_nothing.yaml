# expect-line: 7
# expect: scout*.y, matches no output
modules:
  c: {class: Constant, count: 2}
  f: {class: CooperativeFusion}
connections:
  - {from: "scout*.y", to: f.predictions}
