# expect-line: 6
# expect: module 'scene' (TrackScene), parameter 'speed', a number or a list of numbers, 'fast'
modules:
  scene:
    class: TrackScene
    params: {speed: fast}
