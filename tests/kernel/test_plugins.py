"""Finding module classes: built-ins, plugin files, import paths, entry points."""
import sys
import textwrap

import pytest

from ikaros_py import GraphError, Registry, Runtime, check_module_class, load_graph
from ikaros_py.cli import main


def test_plugin_file_named_by_the_graph_relative_to_it(write):
    write("plug/acc.py", """
        from ikaros_py import Input, Module, Output, Parameter
        class Doubler(Module):
            x = Input()
            y = Output(shape="x")
            def tick(self):
                self.y[...] = 2 * self.x
    """)
    g = write("g.yaml", """
        plugins: [plug/acc.py]
        modules:
          c: {class: Constant, params: {value: 4}}
          d: {class: Doubler}
        connections: [{from: c.y, to: d.x}]
    """)
    rt = Runtime(load_graph(g))
    rt.step()
    assert float(rt["d.y"]) == 8.0


def test_plugin_from_the_command_line_and_import_path(write, tmp_path, monkeypatch, capsys):
    write("pkgdir/myplugins.py", """
        from ikaros_py import Module, Output
        class Seven(Module):
            y = Output(shape=())
            def tick(self):
                self.y[...] = 7
    """)
    g = write("g.yaml", """
        modules:
          s: {class: Seven}
    """)
    with pytest.raises(GraphError, match="unknown module class 'Seven'"):
        load_graph(g)                           # nothing is imported that nothing names
    monkeypatch.syspath_prepend(str(tmp_path / "pkgdir"))
    rt = Runtime(load_graph(g, plugins=["myplugins"]))
    rt.step()
    assert float(rt["s.y"]) == 7
    assert main(["run", str(g), "--ticks", "2", "-q", "--plugin", str(tmp_path / "pkgdir" / "myplugins.py")]) == 0


def test_plugin_that_fails_to_import_names_the_file_and_error(write):
    write("broken.py", """
        import numpy
        raise RuntimeError("no camera driver")
    """)
    g = write("g.yaml", """
        modules: {}
        plugins:
          - broken.py
    """)
    with pytest.raises(GraphError) as e:
        load_graph(g)
    msg = str(e.value)
    assert msg.startswith(f"{g}:3:") and "broken.py" in msg and "RuntimeError: no camera driver" in msg
    assert "(line 2)" in msg


def test_plugin_with_a_syntax_error_and_a_missing_file(write):
    write("bad.py", "def tick(:\n")
    g = write("g.yaml", "plugins: [bad.py, missing.py]\n")
    with pytest.raises(GraphError, match=r"bad\.py failed to import: SyntaxError"):
        load_graph(g)
    g2 = write("g2.yaml", "plugins: [missing.py]\n")
    with pytest.raises(GraphError, match=r"g2\.yaml:1: plugin file not found: .*missing\.py"):
        load_graph(g2)


def test_checker_tells_a_plugin_author_what_is_wrong():
    from ikaros_py import Module, Output

    class NoTick(Module):
        y = Output(shape=(2,))

    class NoShape(Module):
        y = Output()

        def tick(self):
            pass

    class BadDim(Module):
        y = Output(shape=("k", 2))

        def tick(self):
            pass

    assert any("does not implement tick" in p for p in check_module_class(NoTick))
    assert any("declares no shape" in p for p in check_module_class(NoShape))
    assert any("'k' is not a parameter" in p for p in check_module_class(BadDim))
    assert check_module_class(int) and "not a subclass" in check_module_class(int)[0]


def test_entry_point_plugin(tmp_path, monkeypatch, write):
    """An installed distribution declaring the entry-point group ikaros_py.modules."""
    site = tmp_path / "site"
    (site / "epmods").mkdir(parents=True)
    (site / "epmods" / "__init__.py").write_text(textwrap.dedent("""
        from ikaros_py import Module, Output
        class FromEntryPoint(Module):
            \"\"\"Found through an entry point.\"\"\"
            y = Output(shape=(1,))
            def tick(self):
                self.y[0] = 42
    """))
    dist = site / "epmods-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: epmods\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[ikaros_py.modules]\nFromEntryPoint = epmods:FromEntryPoint\n")
    monkeypatch.syspath_prepend(str(site))
    reg = Registry()
    assert "FromEntryPoint" in reg.names()
    assert "epmods" not in sys.modules            # listed, not imported
    g = write("g.yaml", "modules:\n  e: {class: FromEntryPoint}\n")
    rt = Runtime(load_graph(g))
    rt.step()
    assert rt["e.y"][0] == 42
    assert reg.origin("FromEntryPoint").startswith("entry point")


def test_builtins_are_listed_without_being_imported():
    import importlib
    reg = Registry()
    assert {"Constant", "Noise", "Sum", "Scale", "Delay", "Print"} <= set(reg.names())
    for name in ("Constant", "Noise", "Sum", "Scale", "Delay", "Print"):
        cls = reg.get(name)
        assert check_module_class(cls) == []
    assert importlib.import_module("ikaros_py.modules").CATALOG["Sum"].endswith(":Sum")


def test_check_command_tells_the_plugin_author_what_is_wrong(write, capsys):
    plugin = write("mine.py", """
        import numpy as np
        from ikaros_py import Input, Module, Output, Parameter
        class Good(Module):
            x = Input(shape=(3,))
            y = Output(shape="x")
            def tick(self):
                self.y[...] = 2 * self.x
        class NoTick(Module):
            y = Output(shape=(1,))
        class Rebinder(Module):
            y = Output(shape=(2,))
            def tick(self):
                self.y = np.ones(2)
        class Crashes(Module):
            y = Output(shape=(1,))
            def tick(self):
                if self.tick_index == 1:
                    raise ZeroDivisionError("oops")
        class AnyShape(Module):
            x = Input()
            y = Output(shape="x")
            def tick(self):
                self.y[...] = self.x
        class NeedsParam(Module):
            k = Parameter(type="int", doc="no default")
            y = Output(shape=(1,))
            def tick(self):
                pass
    """)
    assert main(["check", str(plugin)]) == 2
    out = capsys.readouterr().out
    assert "Good: ok (built and ticked 3 times with its defaults)" in out
    assert "NoTick: 1 problem(s)" in out and "does not implement tick" in out
    assert "Rebinder: 1 problem(s)" in out and "replaced its output array 'y'" in out
    assert "Crashes: 1 problem(s)" in out and "raised at tick 1: ZeroDivisionError: oops" in out
    assert "AnyShape: ok (built and ticked 3 times with its defaults)" in out and "fed zeros: x (2,)" in out
    assert "NeedsParam: ok (static checks pass)" in out and "parameters k have no default" in out
    good = write("good.py", """
        from ikaros_py import Module, Output
        class Fine(Module):
            y = Output(shape=())
            def tick(self):
                self.y[...] = 1
    """)
    assert main(["check", str(good)]) == 0
    assert main(["check", "no_such_plugin_module"]) == 2


def test_every_builtin_class_passes_the_checker_smoke_run():
    import importlib

    from ikaros_py.checker import check_class
    catalog = importlib.import_module("ikaros_py.modules").CATALOG
    for name, target in catalog.items():
        mod, _, attr = target.partition(":")
        report = check_class(getattr(importlib.import_module(mod), attr))
        assert report.problems == [], (name, report.problems)
