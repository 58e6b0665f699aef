# expect-line: 3
# expect: 'ticks' must be a positive integer, got 0
ticks: 0
modules: {}
