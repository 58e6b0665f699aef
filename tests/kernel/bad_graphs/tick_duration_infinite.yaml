# expect-line: 3
# expect: 'tick_duration' must be a positive number of seconds, inf
tick_duration: .inf
modules:
  c: {class: Counter}
