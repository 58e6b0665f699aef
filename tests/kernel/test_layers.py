"""The layers: the kernel names no module, figure or paper; figures are found through
the entry-point group ikaros_py.figures or a reference the user gives."""
import ast
import json
from pathlib import Path

import pytest

from ikaros_py import Runtime, load_graph
from ikaros_py.cli import main
from ikaros_py.errors import GraphError
from ikaros_py.figures import figure_catalog, load_figure

ROOT = Path(__file__).parents[2]


def _imports(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


@pytest.mark.parametrize("layer, forbidden", [
    ("ikaros_py", ("ikaros_py.modules", "ikaros_paper", "cv2")),
    ("modules", ("ikaros_paper",)),
])
def test_a_layer_imports_nothing_above_it(layer, forbidden):
    for path in (ROOT / layer).rglob("*.py"):
        for name in _imports(path):
            assert not name.startswith(forbidden), f"{path.relative_to(ROOT)} imports {name}"


def test_the_kernel_names_no_figure():
    for path in (ROOT / "ikaros_py").rglob("*.py"):
        text = path.read_text()
        for word in ("fig3", "multi_agent_figures", "tracker_comparison", "opencv"):
            assert word not in text, f"{path.relative_to(ROOT)} names {word}"


def test_the_project_registers_its_figures_as_entry_points():
    catalog = figure_catalog()
    assert {"fig2", "fig3", "fig5", "fig6", "fig7", "fig8", "fig9", "trackers"} <= set(catalog)
    for name in catalog:
        assert callable(load_figure(name))


def test_an_unknown_figure_is_a_clear_error():
    with pytest.raises(GraphError, match=r"unknown figure 'fig33'.*did you mean 'fig3'"):
        load_figure("fig33")
    with pytest.raises(GraphError, match="failed to load"):
        load_figure("no_such_package.figs:draw")


def test_a_figure_the_user_names_by_file_is_drawn(tmp_path, capsys):
    rec_dir = tmp_path / "rec"
    rt = Runtime(load_graph(ROOT / "graphs" / "demo.yaml"))
    rt.run(5, record=rec_dir)
    rt.close()
    (tmp_path / "myfig.py").write_text(
        "def draw(rec, out):\n"
        "    open(out, 'w').write('image')\n"
        "    return {'ticks': rec.ticks}\n")
    out = tmp_path / "out.png"
    assert main(["plot", f"{tmp_path / 'myfig.py'}:draw", str(rec_dir), "-o", str(out)]) == 0
    assert out.read_text() == "image"
    assert json.loads((tmp_path / "out.json").read_text()) == {"ticks": 5}


def test_a_recording_names_the_versions_of_what_provided_its_modules(tmp_path):
    rt = Runtime(load_graph(ROOT / "graphs" / "demo.yaml"))
    rt.run(2, record=tmp_path / "rec")
    rt.close()
    versions = json.loads((tmp_path / "rec" / "meta.json").read_text())["versions"]
    # the kernel's and the built-in modules' distribution, and its direct requirements
    assert {"ikaros-py", "numpy", "PyYAML"} <= set(versions)
