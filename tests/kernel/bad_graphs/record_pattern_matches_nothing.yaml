# expect-warning-line: 6
# expect: warning:, record pattern 'scne.*' matches no output
modules:
  scene: {class: Counter}
record:
  - scne.*
