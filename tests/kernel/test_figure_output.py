"""Figures leave matplotlib's global state alone; plot signals labels elements by meaning;
the PNG drawing without Graphviz has readable labels and an arrowhead per connected pair."""
import subprocess
import sys
from pathlib import Path

import numpy as np

from ikaros_py import Runtime, load_graph, load_recording

ROOT = Path(__file__).parents[2]


def test_figures_switch_no_backend_and_leave_pyplot_alone(tmp_path):
    """A notebook's inline backend must survive a figure (it went blank after matplotlib.use('Agg'))."""
    script = f"""
import sys, matplotlib
matplotlib.use("svg")                      # stands for a notebook's backend: anything but Agg
from ikaros_py import Runtime, load_graph, load_recording
from ikaros_py.drawing import _draw_matplotlib
from ikaros_py.signal_plot import plot_signals
from ikaros_paper import fig3, multi_agent_figures
rt = Runtime(load_graph({str(ROOT / 'graphs' / 'car_color.yaml')!r}), seed=0)
rt.run(400, record={str(tmp_path / 'car')!r}, progress=False); rt.close()
rec = load_recording({str(tmp_path / 'car')!r})
fig3.plot(rec, {str(tmp_path / 'f3.png')!r})
plot_signals(rec, ["attentive_tracker.certainty"], {str(tmp_path / 's.png')!r})
_draw_matplotlib(load_graph({str(ROOT / 'graphs' / 'demo.yaml')!r}), __import__("pathlib").Path({str(tmp_path / 'g.png')!r}))
rt = Runtime(load_graph({str(ROOT / 'graphs' / 'multi_agent.yaml')!r}), seed=0)
rt.run(30, record={str(tmp_path / 'multi')!r}, progress=False); rt.close()
multi_agent_figures.fig5(load_recording({str(tmp_path / 'multi')!r}), {str(tmp_path / 'f5.png')!r})
print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules)
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["svg", "False"]
    for name in ("f3.png", "s.png", "g.png", "f5.png"):
        assert (tmp_path / name).stat().st_size > 5000, name


def test_plot_signals_labels_elements_by_what_the_graph_says(tmp_path, monkeypatch):
    rt = Runtime(load_graph(str(ROOT / "graphs" / "multi_agent.yaml")), seed=0)
    rt.run(20, record=str(tmp_path / "m"), progress=False,
           signals=["scout1.error.error", "sim.positions", "scout1.head.direction", "scout1.attentive_tracker.certainty"])
    rt.close()
    import matplotlib.axes
    labels, ylabels = [], []
    real_plot, real_ylabel = matplotlib.axes.Axes.plot, matplotlib.axes.Axes.set_ylabel
    monkeypatch.setattr(matplotlib.axes.Axes, "plot",
                        lambda ax, x, y, **kw: labels.append(kw.get("label")) or real_plot(ax, x, y, **kw))
    monkeypatch.setattr(matplotlib.axes.Axes, "set_ylabel",
                        lambda ax, text, **kw: ylabels.append(text) or real_ylabel(ax, text, **kw))
    from ikaros_py.signal_plot import plot_signals
    rec = load_recording(tmp_path / "m")
    plot_signals(rec, ["scout1.error.error", "sim.positions", "scout1.head.direction",
                       "scout1.attentive_tracker.certainty"], tmp_path / "s.png")
    # the per-target error: its rows are the scout's targets, which the graph's views name guards
    assert labels[:2] == ["guard 0", "guard 1"]
    assert labels[2:4] == ["guard 0 x", "guard 0 y"] and "scout4 y" in labels[2:14]
    assert labels[14] is None                                       # a scalar needs no legend
    assert labels[15:17] == ["guard 0", "guard 1"]
    assert ylabels == ["m", "m", "rad", "0–1"]                      # units from the outputs' docs


def test_png_without_graphviz_has_readable_labels_and_arrowheads(tmp_path, monkeypatch):
    import matplotlib.axes
    from ikaros_py.drawing import _draw_matplotlib
    texts, arrows = [], []
    real_text, real_annotate = matplotlib.axes.Axes.text, matplotlib.axes.Axes.annotate
    monkeypatch.setattr(matplotlib.axes.Axes, "text",
                        lambda ax, x, y, s, **kw: texts.append((s, kw.get("fontsize"))) or real_text(ax, x, y, s, **kw))
    monkeypatch.setattr(matplotlib.axes.Axes, "annotate",
                        lambda ax, s, **kw: arrows.append(kw["arrowprops"]) or real_annotate(ax, s, **kw))
    graph = load_graph(str(ROOT / "graphs" / "multi_agent.yaml"))
    out = tmp_path / "g.png"
    _draw_matplotlib(graph, out)
    boxes = [(s, size) for s, size in texts if "\n" in s]
    assert len(boxes) == len(graph.instances) and ("epistemic_action\nEpistemicAction", 8) in boxes
    assert min(size for _, size in boxes) >= 7                                # points, at 110 dpi
    pairs = {(c.source, c.target, c.delay > 0) for c in graph.connections}
    assert len(arrows) == len(pairs) and all(a["arrowstyle"] == "-|>" for a in arrows)
    import matplotlib.image
    height, width = matplotlib.image.imread(out).shape[:2]
    assert 600 < width < 4000 and 400 < height < 4000
    assert np.ptp(matplotlib.image.imread(out)) > 0
