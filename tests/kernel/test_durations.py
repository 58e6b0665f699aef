"""A count of ticks (Parameter unit="ticks") written as a duration: "1.5 s", "200 ms"."""
import pytest

from ikaros_py import Module, Output, Parameter, Runtime, load_graph
from ikaros_py.errors import GraphError


class Waits(Module):
    """Counts ticks up to ``wait``, then outputs 1."""
    wait = Parameter(default="1 s", min=1, unit="ticks")
    rules = Parameter(default="project", choices=["project", "paper"])
    grace = Parameter(default="0.5 s", min=0, unit="ticks", default_when={"rules": {"paper": 0}})
    done = Output(shape=(1,))

    def tick(self):
        self.done[0] = float(self.tick_index + 1 >= self.wait)   # tick_index counts from 0


def load(tick_duration, params=None, **kw):
    doc = {"tick_duration": tick_duration, "modules": {"w": {"class": "Waits", "params": params or {}}}}
    return load_graph(doc, plugins=[Waits], **kw)


def test_a_duration_is_the_nearest_number_of_ticks_of_the_graphs_tick():
    assert load(0.1).instances["w"].params["wait"] == 10          # the class default, "1 s"
    assert load(0.05).instances["w"].params["wait"] == 20
    assert load(0.04).instances["w"].params["wait"] == 25
    assert load(0.03).instances["w"].params["wait"] == 33         # 33.3 ticks: the nearest
    assert load(0.1, {"wait": "250 ms"}).instances["w"].params["wait"] == 3     # 2.5: half up
    assert load(0.1, {"wait": 7}).instances["w"].params["wait"] == 7            # ticks as before


def test_set_and_tick_duration_overrides_both_count():
    g = load(0.1, overrides={"w.wait": "2s"})
    assert g.instances["w"].params["wait"] == 20
    g = load(0.1, overrides={"tick_duration": "0.05"})             # the default follows the new tick
    assert g.instances["w"].params["wait"] == 20


def test_default_when_and_durations_together():
    assert load(0.1).instances["w"].params["grace"] == 5
    g = load_graph({"tick_duration": 0.1, "params": {"rules": "paper"}, "modules": {"w": {"class": "Waits"}}},
                   plugins=[Waits])
    assert g.instances["w"].params["grace"] == 0


def test_the_module_sees_ticks_and_runs_by_them():
    for dt, first in ((0.1, 10), (0.05, 20)):
        rt = Runtime(load(dt))
        seen = []
        for _ in range(first + 2):
            rt.run(1)
            seen.append(float(rt.built.outputs["w.done"][0]))
        assert seen.index(1.0) + 1 == first                        # done from tick `first` on
        rt.close()


def test_bad_durations_are_located_errors():
    with pytest.raises(GraphError, match=r"'wait' expects an integer number of ticks or a duration"):
        load(0.1, {"wait": "1 hour"})
    with pytest.raises(GraphError, match=r"'wait' must be >= 1, got 0 \(10 ms is 0 ticks of 0.1 s\)"):
        load(0.1, {"wait": "10 ms"})                               # 0.1 ticks: the bounds apply to ticks
    with pytest.raises(GraphError, match=r"--set w.wait"):
        load(0.1, overrides={"w.wait": "2 min"})


def test_a_parameter_without_unit_ticks_takes_no_duration():
    class Plain(Module):
        n = Parameter(default=3)
        out = Output(shape=(1,))

        def tick(self):
            pass
    with pytest.raises(GraphError, match="expects an integer"):
        load_graph({"modules": {"p": {"class": "Plain", "params": {"n": "1 s"}}}}, plugins=[Plain])


def test_describe_says_a_duration_is_taken():
    text = Waits.parameters["wait"].describe_type()
    assert "ticks" in text and "duration" in text
    assert "duration" not in Parameter(default=3).describe_type()
