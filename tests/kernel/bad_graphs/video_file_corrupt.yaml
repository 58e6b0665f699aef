# expect-line: 4
# expect: parameter 'path', parts/corrupt.mp4
modules:
  video: {class: VideoSource, params: {path: parts/corrupt.mp4}}
