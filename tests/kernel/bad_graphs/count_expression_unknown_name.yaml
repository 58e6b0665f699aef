# expect-line: 4
# expect: ${scouts}, no enclosing group or graph defines, scouts
modules:
  c: {class: Constant, count: "${scouts * 2}"}
