# args: --set scene.lighting=.nan
# expect-where: --set
# expect: module 'scene' (TrackScene), parameter 'lighting' must be a finite number, (--set scene.lighting)
modules:
  scene: {class: TrackScene}
