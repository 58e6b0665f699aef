"""Deprecated location: the shared planar geometry is ``ikaros_py.modules.geometry``."""
from ..geometry import *  # noqa: F403
from ..geometry import __all__  # noqa: F401
