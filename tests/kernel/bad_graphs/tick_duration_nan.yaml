# expect-line: 3
# expect: 'tick_duration' must be a positive number of seconds, nan
tick_duration: .nan
modules:
  c: {class: Counter}
