"""Deprecated: the modules that lived here moved.

``CooperativeFusion`` is in ``ikaros_py.modules.robots``, ``PredictionError`` in
``ikaros_py.modules.measure``; the figures went to the paper layer ``ikaros_paper``
(``experiments/paper/``).  ``from ikaros_py.modules.analysis import CooperativeFusion``
still works, with a DeprecationWarning.
"""
import importlib
import warnings

_MOVED = {
    "CooperativeFusion": "ikaros_py.modules.robots.cooperative_fusion",
    "PredictionError": "ikaros_py.modules.measure.prediction_error",
}


def __getattr__(name):
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warnings.warn(f"ikaros_py.modules.analysis.{name} moved to {_MOVED[name]}", DeprecationWarning, stacklevel=2)
    return getattr(importlib.import_module(_MOVED[name]), name)
