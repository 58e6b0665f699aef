# A minimal graph: a constant is accumulated, mixed with a damped, delayed echo of itself.
description: demo of the runtime — a plugin, a delayed feedback loop, noise, recording
tick_duration: 0.05          # seconds per tick
ticks: 200                   # default run length; --ticks overrides
plugins: [plugins/accumulate.py]
modules:
  src:   {class: Constant, params: {value: [1.0, 2.0]}}
  acc:   {class: Accumulate, params: {gain: 0.5}}
  mix:   {class: Sum}
  echo:  {class: Scale, params: {factor: -0.5}}
  noise: {class: Noise, params: {size: 2, std: 0.1}}
connections:
  - {from: src.y, to: acc.x}
  - {from: acc.y, to: mix.a}
  - {from: echo.y, to: mix.b, delay: 1}   # feedback needs delay >= 1
  - {from: mix.y, to: echo.x}
record: [acc.y, mix.y, noise.y]
