# expect-line: 7
# expect: delay 1000000000 on 'c.y' needs, GiB of past values, more than this machine's memory
modules:
  c: {class: Noise, params: {size: 1000}}
  s: {class: Scale}
connections:
  - {from: c.y, to: s.x, delay: 1000000000}
