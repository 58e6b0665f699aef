"""The scouts' rule durations are stated in seconds (Parameter unit="ticks" takes "1 s"): they keep
their meaning when the tick changes (issue 22: the tick 0.05 condition halved them)."""
import subprocess
import sys

import numpy as np

from ikaros_py import load_graph


def test_the_scouts_rules_follow_the_tick():
    """The scout graph's durations (lead, linger, return_ticks, overdue) are seconds: at 0.05 s a tick
    they are twice the ticks they are at 0.1 s."""
    from ikaros_py.builtins import resolve
    graph = resolve("multi_agent.yaml", "graphs")
    a = load_graph(graph)
    b = load_graph(graph, overrides={"tick_duration": "0.05"})
    for inst, param in (("scout1.epistemic_action", "lead"), ("scout1.epistemic_action", "linger"),
                        ("scout1.epistemic_action", "return_ticks"), ("scout1.attentive_tracker", "overdue")):
        ta, tb = a.instances[inst].params[param], b.instances[inst].params[param]
        assert ta > 0 and tb == 2 * ta, (inst, param, ta, tb)
    assert np.isclose(a.tick_duration * a.instances["scout1.epistemic_action"].params["lead"], 1.0)


def test_describe_on_the_command_line_shows_the_duration_default():
    r = subprocess.run([sys.executable, "-m", "ikaros_py.cli", "describe", "EpistemicAction"], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert "1 s" in r.stdout and "duration" in r.stdout
