# expect-line: 5
# expect: module 'video' (VideoSource), parameter 'path', nowhere.mp4
modules:
  video: {class: VideoSource, params:
    {path: nowhere.mp4}}
