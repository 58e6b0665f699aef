# expect-line: 6
# expect: __import__, is not allowed
params:
  n: 2
modules:
  c: {class: Constant, count: "${__import__('os').getpid()}"}
