"""Plugins at their edges: a class-name clash between two plugin files is
refused naming both; threads a plugin leaves running do not keep the command alive;
BaseException subclasses from a plugin are the plugin's failure (Ctrl-C keeps its meaning);
plugin files' hashes are in meta.json ``sources``."""
import hashlib
import json
import subprocess
import sys
import textwrap

import pytest

from ikaros_py import GraphError, load_graph
from ikaros_py.cli import main

FOO = '''
from ikaros_py import Module, Output

class Foo(Module):
    """{doc}"""
    y = Output(shape=(1,))

    def tick(self):
        self.y[0] = {value}
'''


def one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err.strip()


def two_groups(write, second_value=2):
    write("a/foo.py", FOO.format(doc="A", value=1))
    write("b/foo.py", FOO.format(doc="B", value=second_value))
    write("a/group.yaml", "plugins: [foo.py]\nmodules:\n  f: {class: Foo}\n")
    write("b/group.yaml", "plugins: [foo.py]\nmodules:\n  f: {class: Foo}\n")
    return write("top.yaml", "modules:\n  ga: {graph: a/group.yaml}\n  gb: {graph: b/group.yaml}\n")


def test_two_plugin_files_defining_one_class_name_are_refused_naming_both(write, tmp_path, capsys):
    g = two_groups(write)
    assert main(["validate", str(g)]) == 2
    line = one_line(capsys)
    assert line.startswith(f"{tmp_path / 'b' / 'group.yaml'}:1: two plugins define a module class named 'Foo'")
    assert str(tmp_path / "a" / "foo.py") in line and str(tmp_path / "b" / "foo.py") in line


def test_one_plugin_file_named_by_two_groups_is_one_class(write):
    write("shared/foo.py", FOO.format(doc="A", value=1))
    write("a.yaml", "plugins: [shared/foo.py]\nmodules:\n  f: {class: Foo}\n")
    write("b.yaml", "plugins: [shared/foo.py]\nmodules:\n  f: {class: Foo}\n")
    g = write("top.yaml", "modules:\n  ga: {graph: a.yaml}\n  gb: {graph: b.yaml}\n")
    graph = load_graph(g)
    assert graph.instances["ga.f"].cls is graph.instances["gb.f"].cls


def test_a_plugin_clashing_with_a_plugin_on_the_command_line_is_refused(write, tmp_path):
    write("a/foo.py", FOO.format(doc="A", value=1))
    other = write("b/foo.py", FOO.format(doc="B", value=2))
    g = write("a/g.yaml", "plugins: [foo.py]\nmodules:\n  f: {class: Foo}\n")
    with pytest.raises(GraphError, match="two plugins define a module class named 'Foo'"):
        load_graph(g, plugins=[str(other)])


def test_plugin_file_hashes_are_in_the_recording_sources(write, tmp_path):
    plugin = write("p/foo.py", FOO.format(doc="A", value=1))
    extra = write("extra.py", FOO.format(doc="E", value=3).replace("Foo", "Bar"))
    g = write("g.yaml", "plugins: [p/foo.py]\nmodules:\n  f: {class: Foo}\nrecord: [f.y]\n")
    rec = tmp_path / "R"
    assert main(["run", str(g), "--ticks", "2", "--record", str(rec), "-q", "--plugin", str(extra)]) == 0
    sources = json.loads((rec / "meta.json").read_text())["sources"]
    assert sources[str(plugin.resolve())] == hashlib.sha256(plugin.read_bytes()).hexdigest()
    assert sources[str(extra.resolve())] == hashlib.sha256(extra.read_bytes()).hexdigest()
    assert str(g) in sources                                      # the graph file's is still there
    plugin.write_text(plugin.read_text().replace("= 1", "= 5"))     # a changed plugin: a changed hash
    assert load_graph(g).sources[str(plugin.resolve())] != sources[str(plugin.resolve())]


THREAD = '''
import threading
from ikaros_py import Module, Output

STOP = threading.Event()

class Spawner(Module):
    """Starts a thread that is not a daemon and never ends by itself."""
    y = Output(shape=(1,))

    def init(self):
        threading.Thread(target=STOP.wait, name="plugin-worker").start()

    def tick(self):
        self.y[0] += 1
'''


def test_a_non_daemon_plugin_thread_does_not_keep_the_command_alive(write, tmp_path):
    write("spawn.py", THREAD)
    g = write("g.yaml", "plugins: [spawn.py]\nmodules:\n  s: {class: Spawner}\n")
    code = "import sys; from ikaros_py.cli import main; sys.exit(main())"
    # without the fix this process never exits: the timeout is the hang detector, not a measurement
    p = subprocess.run([sys.executable, "-c", code, "run", str(g), "--ticks", "3", "-q"], capture_output=True,
                       text=True, timeout=120, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "1 thread(s) started by a plugin still running" in p.stderr and "'plugin-worker'" in p.stderr


def test_in_process_the_command_warns_and_returns(write, capsys, monkeypatch):
    import ikaros_py.cli as cli
    monkeypatch.setattr(cli, "THREAD_WAIT", 0.05)
    write("spawn.py", THREAD)
    g = write("g.yaml", "plugins: [spawn.py]\nmodules:\n  s: {class: Spawner}\n")
    import threading
    try:
        assert main(["run", str(g), "--ticks", "3", "-q"]) == 0
        assert "still running after the command ended" in capsys.readouterr().err
    finally:
        for t in threading.enumerate():
            if t.name == "plugin-worker":
                sys.modules[[m for m in sys.modules if m.startswith("ikaros_plugin_spawn")][0]].STOP.set()
                t.join(10)


DOOM = '''
from ikaros_py import Module, Output

class Doom(BaseException):
    """Not an Exception: a plugin's own BaseException subclass."""

{top}

class Boom(Module):
    """Raises Doom at tick 2."""
    y = Output(shape=(1,))

    def tick(self):
        if self.tick_index == 2:
            raise {what}
        self.y[0] += 1
'''


def test_a_base_exception_from_a_plugin_tick_is_exit_1_naming_instance_and_tick(write, capsys):
    write("doom.py", DOOM.format(top="", what='Doom("the end")'))
    g = write("g.yaml", "plugins: [doom.py]\nmodules:\n  b: {class: Boom}\n")
    assert main(["run", str(g), "--ticks", "5", "-q"]) == 1
    line = one_line(capsys)
    assert line == "error: module 'b' (Boom) raised at tick 2: Doom: the end"


def test_a_base_exception_from_a_plugin_import_is_exit_2_with_its_line(write, tmp_path, capsys):
    plugin = write("doom.py", DOOM.format(top='raise Doom("at import")', what="Doom()"))
    g = write("g.yaml", "plugins: [doom.py]\nmodules:\n  b: {class: Boom}\n")
    assert main(["validate", str(g)]) == 2
    line = one_line(capsys)
    assert line == f"{g}:1: plugin {plugin.resolve()} failed to import: Doom: at import (line 6)"


def test_keyboard_interrupt_from_a_tick_keeps_its_meaning(write, capsys):
    write("doom.py", DOOM.format(top="", what="KeyboardInterrupt()"))
    g = write("g.yaml", "plugins: [doom.py]\nmodules:\n  b: {class: Boom}\n")
    assert main(["run", str(g), "--ticks", "5", "-q"]) == 130
    assert one_line(capsys) == "stopped by SIGINT"


def test_a_base_exception_from_close_is_the_module_s_failure(write, capsys):
    plugin = textwrap.dedent(DOOM.format(top="", what="Doom()")) + textwrap.dedent('''
        class Closer(Boom):
            """Raises Doom in close()."""
            def tick(self):
                pass

            def close(self):
                raise Doom("in close")
        ''')
    write("doom.py", plugin)
    g = write("g.yaml", "plugins: [doom.py]\nmodules:\n  c: {class: Closer}\n")
    assert main(["run", str(g), "--ticks", "1", "-q"]) == 1
    assert one_line(capsys) == "error: module 'c' (Closer) raised in close(): Doom: in close"


DOOM_AT = '''
from ikaros_py import Module, Output

class Doom(BaseException):
    """Not an Exception: a plugin's own BaseException subclass."""

class Boom(Module):
    """Raises Doom in {where}."""
    y = Output(shape={shape})

    def __init__(self):
        super().__init__()
        if "{where}" == "__init__":
            raise Doom("in __init__")

    def init(self):
        if "{where}" == "init":
            raise Doom("in init")

    def tick(self):
        pass
'''


@pytest.mark.parametrize("where, shape, said", [
    ("__init__", "(1,)", "creating it failed: Doom: in __init__"),
    ("init", "(1,)", "init failed: Doom: in init"),
    ("shape", "lambda m: (_ for _ in ()).throw(Doom('in the shape rule'))",
     "the shape rule of output 'y' failed: Doom: in the shape rule"),
])
def test_a_base_exception_from_a_plugin_while_building_is_exit_2_at_the_instance(where, shape, said, write, capsys):
    write("doom.py", DOOM_AT.format(where=where, shape=shape))
    g = write("g.yaml", "plugins: [doom.py]\nmodules:\n  b: {class: Boom}\n")
    assert main(["run", str(g), "--ticks", "3", "-q"]) == 2
    line = one_line(capsys)
    assert line.startswith(f"{g}:3: ") and said in line, line
