import textwrap
import tracemalloc
from pathlib import Path

import pytest

HERE = Path(__file__).parent


@pytest.fixture
def write(tmp_path):
    """write("name.yaml", text) -> Path; dedents the text."""

    def _write(name, text):
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text).lstrip("\n"))
        return path

    return _write


@pytest.fixture
def lockstep():
    """lockstep(graph, ticks, seed=3) -> (serial, batched): the two executors' runs of a graph tick
    by tick, every output equal bit for bit after every tick."""
    from ikaros_py import Runtime
    from ikaros_py.batched import BatchedExecutor
    from ikaros_py.executor import SerialExecutor

    def run(graph, ticks, seed=3):
        serial = Runtime(graph, seed=seed, executor=SerialExecutor)
        batched = Runtime(graph, seed=seed, executor=BatchedExecutor)
        for t in range(ticks):
            serial.step()
            batched.step()
            for name, arr in serial.outputs.items():
                other = batched.outputs[name]
                assert arr.tobytes() == other.tobytes(), (name, t, arr, other)
        return serial, batched

    return run


@pytest.fixture
def plugin_file():
    return HERE / "kernel" / "plugins" / "kernel_modules.py"


def _peak_allocation(step, ticks: int) -> int:
    """Bytes allocated at peak (above what was live before) while calling ``step()`` ``ticks`` times."""
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        for _ in range(ticks):
            step()
        return tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()


@pytest.fixture
def peak_allocation():
    """peak_allocation(step, ticks) -> bytes: the steady-state allocation check of the hot path."""
    return _peak_allocation
