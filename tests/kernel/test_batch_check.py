"""`ikaros-py check` compares a class's batch_tick with its tick on generated inputs and
says which output (or State), instance and tick differ."""
from ikaros_py.checker import check_class
from ikaros_py.cli import main

PLUGIN = """
import numpy as np
from ikaros_py import Input, Module, Output, Parameter, State


class Counting(Module):
    '''y = x * (ticks so far), in the plain tick and in three batched versions.'''
    x = Input(shape=(3,))
    y = Output(shape=(3,))
    gain = Parameter(default=1.0, doc="multiplier")
    _n = State(doc="ticks so far")
    _last = State(doc="the last x")

    def init(self):
        self._n = 0
        self._last = np.zeros(3)

    def tick(self):
        self._n += 1
        self._last[...] = self.x
        self.y[...] = self.x * (self.gain * self._n)

    @classmethod
    def check_params(cls, rng, index):
        return {"gain": float(rng.uniform(0.5, 2.0))}

    @classmethod
    def check_inputs(cls, rng, index):
        return {"x": rng.uniform(1.0, 2.0, 3)} if index is None else {}

    @classmethod
    def batch_tick(cls, instances):
        def run():
            for m in instances:
                m._n += 1
                m._last[...] = m.x
                m.y[...] = m.x * (m.gain * m._n)
        return run


class CapsItsCount(Counting):
    @classmethod
    def batch_tick(cls, instances):
        def run():
            for m in instances:
                m._n = min(m._n + 1, 3)          # wrong from the fourth tick (tick 3) on
                m._last[...] = m.x
                m.y[...] = m.x * (m.gain * m._n)
        return run


class ForgetsItsState(Counting):
    @classmethod
    def batch_tick(cls, instances):
        def run():
            for m in instances:
                m._n += 1                        # outputs right, _last never written
                m.y[...] = m.x * (m.gain * m._n)
        return run
"""


def test_a_wrong_batch_tick_is_reported_with_its_output_instance_and_tick(write, capsys):
    plugin = write("batching.py", PLUGIN)
    assert main(["check", str(plugin)]) == 2
    out = capsys.readouterr().out
    assert "Counting: ok (built and ticked 3 times with its defaults); state: save -> load -> tick as " \
           "uninterrupted; batch_tick: as tick on 4 instances" in out
    assert "CapsItsCount: 1 problem(s)" in out
    assert "batch_tick differs from tick: output 'y' of instance 0 (m0) at tick 3" in out
    assert "ForgetsItsState: 1 problem(s)" in out
    assert "batch_tick differs from tick: State '_last' of instance 0 (m0) after tick 0" in out


def test_visual_filter_batch_tick_passes_and_the_check_can_fail_it(monkeypatch):
    import math

    from ikaros_py.modules import geometry
    from ikaros_py.modules.robots import visual_filter_batch
    from ikaros_py.modules.robots.visual_filter import VisualFilter
    report = check_class(VisualFilter)
    assert report.problems == [] and report.batch_checked == 32        # 2 x batch_min_instances
    # the generated inputs reach the edge cases: a batch that treats a fov bound met exactly or a
    # touching body as not met (< instead of <=) is caught.  The batch's function runs as Python
    # here (the module's globals, so the strict geometry below, are what it calls)

    def strict_field(ox, oy, heading, x, y, half_fov, reach):
        dx, dy = x - ox, y - oy
        dist = math.hypot(dx, dy)
        if not dist <= reach:
            return False
        if half_fov >= math.pi or dist == 0.0:
            return True
        return abs(geometry.wrap_angle_scalar(math.atan2(dy, dx) - heading)) < half_fov

    def strict_bodies(x0, y0, x1, y1, poses, rows, radius):
        dx, dy = x1 - x0, y1 - y0
        length2 = dx * dx + dy * dy
        for j in rows:
            cx, cy = poses[3 * j], poses[3 * j + 1]
            t = ((cx - x0) * dx + (cy - y0) * dy) / length2 if length2 > 0.0 else 0.0
            t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
            ex, ey = x0 + t * dx - cx, y0 + t * dy - cy
            if ex * ex + ey * ey < radius * radius:
                return True
        return False
    monkeypatch.setattr(visual_filter_batch, "_COMPILED", [visual_filter_batch.visual_filters])
    for name, strict in (("in_visual_field_scalar", strict_field), ("sight_blocked_by_bodies", strict_bodies)):
        with monkeypatch.context() as m:
            m.setattr(visual_filter_batch, name, strict)
            report = check_class(VisualFilter)
        assert report.problems and "batch_tick differs from tick: output '" in report.problems[0], name
