"""ikaros-py: a Python runtime for Ikaros-style dataflow module graphs.

The public API::

    from ikaros_py import Module, Input, Output, Parameter      # writing modules
    from ikaros_py import load_graph, Runtime, load_recording   # running graphs
    from ikaros_py import load_results, load_sweep              # sweeps: the results table, the runs
    from ikaros_py import ModuleHarness                         # testing one module
"""
from .errors import GraphError, IkarosError, RunError, Stopped
from .graph import Graph, load_graph
from .module import Input, Module, Output, Parameter, State, Transient, Unresolved
from .plugins import Registry, check_module_class
from .recording import load_recording
from .runtime import Runtime
from .testing import ModuleHarness

__version__ = "0.1.0"


def __getattr__(name):
    # the sweep machinery (process pools, csv, ...) is imported on first use: a plain run
    # does not pay for it at start-up
    if name in ("load_results", "load_sweep"):
        from . import sweep
        return getattr(sweep, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["Module", "Input", "Output", "Parameter", "State", "Transient", "Unresolved", "load_graph", "Graph", "Runtime",
           "load_recording", "load_results", "load_sweep", "Registry", "check_module_class", "GraphError",
           "RunError", "Stopped", "IkarosError", "ModuleHarness"]
