"""The executor seam: a serial executor over the built graph with a small public interface;
the built graph's named steps; the kernel's per-instance state in one reserved binding."""
from pathlib import Path

import pytest

from ikaros_py import Module, Output, Runtime, check_module_class, load_graph
from ikaros_py.build import BuiltGraph
from ikaros_py.errors import RunError
from ikaros_py.executor import SerialExecutor
from ikaros_py.module import BINDING_ATTRIBUTE

GRAPH = """
plugins: [{plugins}]
modules:
  c: {{class: Counter}}
  a: {{class: Accumulate}}
  b: {{class: Accumulate}}
connections:
  - {{from: c.y, to: a.x}}
  - {{from: c.y, to: b.x, delay: 2}}
"""


@pytest.fixture
def rt(write, plugin_file):
    rt = Runtime(load_graph(write("g.yaml", GRAPH.format(plugins=plugin_file))))
    yield rt
    rt.close()


def test_the_executor_steps_ticks_and_shows_its_order_outputs_and_buffers(rt):
    ex = rt.executor
    assert isinstance(ex, SerialExecutor) and isinstance(rt.built, BuiltGraph)
    assert ex.order == ["c", "a", "b"]
    assert ex.step(5) == 5 and rt.tick_index == 5
    [(buf, source, delay)] = ex.buffers
    assert delay == 2 and source is ex.outputs["c.y"]
    # Counter: y = tick.  After ticks 0..4 the buffer is what b sees at tick 5: c at tick 3
    assert source[()] == 4 and buf[()] == 3
    assert ex.outputs["a.y"][()] == sum(range(5)) and ex.outputs["b.y"][()] == sum(range(3))


def test_a_runtime_runs_the_executor_it_is_given(write, plugin_file):
    made = []

    class Counting(SerialExecutor):
        def step(self, n=1, after_tick=None):
            made.append(n)
            return super().step(n, after_tick)

    rt = Runtime(load_graph(write("g.yaml", GRAPH.format(plugins=plugin_file))), executor=Counting)
    assert rt.run(10) == 10 and sum(made) == 10
    rt.step()
    assert made[-1] == 1


def test_a_module_error_names_the_module_and_the_tick():
    class Fails(Module):
        """Raises at tick 3."""
        y = Output(shape=(1,))

        def tick(self):
            if self.tick_index == 3:
                raise ValueError("boom")

    rt = Runtime(load_graph({"plugins": [Fails], "modules": {"f": {"class": "Fails"}}}))
    with pytest.raises(RunError, match=r"module 'f' \(Fails\) raised at tick 3: ValueError: boom"):
        rt.executor.step(10)
    assert rt.tick_index == 3


def test_the_kernel_writes_one_reserved_attribute_on_a_module(rt):
    for mod in rt.built.modules.values():
        private = {k for k in vars(mod) if k.startswith("_")}
        assert private == {BINDING_ATTRIBUTE}, (mod.name, private)
        assert mod._binding.clock is rt.clock


def test_a_class_using_the_reserved_name_is_rejected():
    class Clash(Module):
        """Uses the kernel's name."""
        y = Output(shape=(1,))
        _binding = None

        def tick(self):
            pass

    problems = check_module_class(Clash)
    assert any("'_binding'" in p and "reserves" in p for p in problems)


def test_a_class_using_the_flat_views_name_is_rejected():
    from ikaros_py import Input, Parameter

    class OwnFlat(Module):
        y = Output(shape=(1,))
        flat = Parameter(default=1.0)

        def tick(self):
            pass

    class FlatPort(Module):
        flat = Input()
        y = Output(shape=(1,))

        def tick(self):
            pass

    class FineName(Module):              # the port is called flat in the graph, not in Python
        flat_in = Input(name="flat")
        y = Output(shape=(1,))

        def tick(self):
            pass

    for cls in (OwnFlat, FlatPort):
        assert any("'flat'" in p and "flat views" in p for p in check_module_class(cls)), cls
    assert check_module_class(FineName) == []


def test_the_build_steps_run_in_their_documented_order(monkeypatch):
    """What build() and the Runtime actually call, in order, against the list of the docstring."""
    import ikaros_py.build as b
    import ikaros_py.runtime as runtime_module
    steps = ["instantiate", "order_modules", "resolve_shapes", "check_inputs", "allocate_outputs",
             "bind_inputs", "init_modules"]
    doc = b.__doc__
    assert [doc.index(f"``{s}``") for s in steps] == sorted(doc.index(f"``{s}``") for s in steps)
    called = []

    def spy(name, real):
        def wrapper(*args, **kwargs):
            called.append(name)
            return real(*args, **kwargs)
        return wrapper
    for s in steps:
        monkeypatch.setattr(b, s, spy(s, getattr(b, s)))
    monkeypatch.setattr(runtime_module, "init_modules", b.init_modules)   # the Runtime's own name for it
    rt = Runtime(load_graph(Path(__file__).parents[2] / "graphs" / "demo.yaml"))
    rt.close()
    assert called == steps


def test_connections_are_copied_as_bytes_where_the_dtypes_match_and_cast_where_not():
    """byte_copies: same dtype and C-contiguous -> memoryview pairs (a byte copy, cheaper than
    np.copyto on small arrays); a cast or a strided view keeps np.copyto; both copy what copyto does."""
    import numpy as np

    from ikaros_py.executor import byte_copies
    f_src, f_dst = np.array([1.5, np.nan, -0.0]), np.zeros(3)
    b_src, b_dst = np.array([True, False]), np.zeros(2, bool)
    i_src, i_dst = np.arange(3), np.zeros(3)                      # int -> float: a cast
    s_src, s_dst = np.arange(6.0).reshape(2, 3)[:, 1], np.zeros(2)  # strided source
    views, arrays = byte_copies([(f_dst, f_src), (b_dst, b_src), (i_dst, i_src), (s_dst, s_src)])
    assert len(views) == 2 and [a[0] is i_dst or a[0] is s_dst for a in arrays] == [True, True]
    for dst, src in views:
        dst[:] = src
    for dst, src in arrays:
        np.copyto(dst, src)
    assert f_dst[0] == 1.5 and np.isnan(f_dst[1]) and np.signbit(f_dst[2])     # the bytes, -0.0 too
    assert b_dst.tolist() == [True, False] and i_dst.tolist() == [0.0, 1.0, 2.0] and s_dst.tolist() == [1.0, 4.0]
