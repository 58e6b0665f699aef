"""Graph files: YAML with line marks → a checked description (no arrays, no running)."""
from .loader import load_graph
from .model import ConnectionSpec, Graph, GroupSpec, InstanceSpec, Where

__all__ = ["load_graph", "Graph", "InstanceSpec", "ConnectionSpec", "GroupSpec", "Where"]
