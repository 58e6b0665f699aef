# expect-line: 4
# expect: parts/broken_plugin.py failed to import, ModuleNotFoundError, no_such_driver, (line 3)
plugins:
  - parts/broken_plugin.py
modules: {}
