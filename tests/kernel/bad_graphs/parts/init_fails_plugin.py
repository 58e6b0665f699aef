"""A plugin whose init raises (used by tests/bad_graphs/module_init_fails.yaml)."""
from ikaros_py import Module, Output


class FailsInInit(Module):
    """Looks up a calibration that is not there."""

    y = Output(shape=(1,), doc="never written")

    def init(self):
        {}["calibration"]

    def tick(self):
        pass
