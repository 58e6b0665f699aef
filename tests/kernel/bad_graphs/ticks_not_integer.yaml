# expect-line: 3
# expect: 'ticks' must be a positive integer, got 2.5
ticks: 2.5
modules: {}
