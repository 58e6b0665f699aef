"""Ikaros 3's standard modules, with Ikaros's class names, ports, parameters and defaults.

Registered as ``ikaros.<Name>`` (``class: ikaros.Add`` in YAML) so that they do not clash
with the built-ins of the same name (``Sum``, ``Noise``, ``Scale``...); in an Ikaros
``.ikg`` file ``class="Add"`` means ``ikaros.Add``.  Each class's docstring names the
Ikaros source it follows (github.com/ikaros-project/ikaros, ``Source/Modules/...``).
"""

PREFIX = "ikaros."

NAMES = ("Constant", "Print", "Add", "Subtract", "Multiply", "Divide", "Scale", "Sum", "Average", "Max",
         "Min", "Integrator", "TimeSeries", "FunctionGenerator", "Randomizer", "Noise", "Threshold",
         "Logger", "OutputFile", "InputFile", "Module")


def ikaros_class(name: str) -> str | None:
    """The registry key of Ikaros class ``name`` (``"Add"`` -> ``"ikaros.Add"``), None if not in the family."""
    return PREFIX + name if name in NAMES else None
