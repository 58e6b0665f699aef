"""Module.flat: the builder's one scheme of fast views of a module's ports (ikaros_py/flat.py)."""
import numpy as np
import pytest

from ikaros_py import Input, Module, Output, Parameter, Runtime, load_graph
from ikaros_py.state import snapshot


class Source(Module):
    out = Output(shape=(2, 3))

    def tick(self):
        self.out[...] = np.arange(6.0).reshape(2, 3) + self.tick_index


class Reader(Module):
    """Sums its input through self.flat and writes the sum and element [1, 2]."""
    x = Input()
    gain = Input(optional=True)
    certainty_in = Input(name="certainty", optional=True)    # shares its port name with the output
    certainty = Output(shape=(1,))
    total = Output(shape=(2,))
    scale = Parameter(default=1.0)

    def tick(self):
        f = self.flat
        x = f.x
        g = 1.0 if f.gain is None else f.gain[0]
        f.total[0] = sum(x) * self.scale * g
        f.total[1] = x[1 * 3 + 2]                 # element [1, 2] of the (2, 3) input
        f.certainty[0] = 0.5 if f.certainty_in is None else f.certainty_in[0]


def build():
    doc = {"modules": {"s": {"class": "Source"}, "r": {"class": "Reader"}},
           "connections": [{"from": "s.out", "to": "r.x"}]}
    return Runtime(load_graph(doc, plugins=[Source, Reader]))


def test_the_views_read_and_write_the_ports():
    rt = build()
    rt.run(3)
    r = rt.built.modules["r"]
    assert rt.built.outputs["r.total"].tolist() == [sum(range(6)) + 6 * 2, 5.0 + 2]
    assert rt.built.outputs["r.certainty"][0] == 0.5          # the output, not the unconnected input
    assert r.flat.gain is None and r.flat.certainty_in is None
    assert r.flat.x is r.flat.x                                 # made once, then a plain attribute
    r.flat.total[0] = 7.0                                       # shares memory with the output
    assert rt.built.outputs["r.total"][0] == 7.0
    rt.close()


def test_an_input_view_is_read_only_and_a_name_that_is_no_port_is_refused():
    rt = build()
    rt.run(1)
    r = rt.built.modules["r"]
    with pytest.raises(TypeError):
        r.flat.x[0] = 1.0
    with pytest.raises(AttributeError, match="no port attribute 'scale'.*certainty_in"):
        _ = r.flat.scale
    with pytest.raises(AttributeError, match="the kernel's"):
        r.flat.x = None
    rt.close()


def test_the_views_are_no_state_of_the_module(tmp_path):
    rt = build()
    r = rt.built.modules["r"]
    rt.run(1)
    assert "flat" not in snapshot(r)          # the kernel's cache: neither saved nor 'undeclared'
    path = rt.save_state(tmp_path / "s.npz")
    rt2 = build()
    rt2.load_state(path)
    rt.run(2)
    rt2.run(2)
    assert np.array_equal(rt.built.outputs["r.total"], rt2.built.outputs["r.total"])
    rt.close()
    rt2.close()
