"""The built-in modules of ikaros-py (installed as the package ``ikaros_py.modules``).

``CATALOG`` maps each class name to ``"module.path:Class"``; the kernel reads it to
find built-ins and imports a module file only when a graph uses its class.
"""

CATALOG = {
    # basic
    "Constant": "ikaros_py.modules.basic.constant:Constant",
    "Noise": "ikaros_py.modules.basic.noise:Noise",
    "Sum": "ikaros_py.modules.basic.sum:Sum",
    "Scale": "ikaros_py.modules.basic.scale:Scale",
    "Delay": "ikaros_py.modules.basic.delay:Delay",
    "Print": "ikaros_py.modules.basic.print:Print",
    "Counter": "ikaros_py.modules.basic.counter:Counter",
}
