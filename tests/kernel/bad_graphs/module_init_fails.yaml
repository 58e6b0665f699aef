# expect-line: 5
# expect: module 'f' (FailsInInit), init failed, KeyError, 'calibration'
plugins: [parts/init_fails_plugin.py]
modules:
  f: {class: FailsInInit}
