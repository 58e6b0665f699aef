"""The ikaros-py command: subcommands, exit codes, messages without tracebacks."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ikaros_py import load_recording
from ikaros_py.cli import main

ROOT = Path(__file__).parents[2]
DEMO = ROOT / "graphs" / "demo.yaml"


def test_run_demo_records_and_reports(tmp_path, capsys):
    rc = main(["run", str(DEMO), "--ticks", "30", "--record", str(tmp_path / "demo")])
    assert rc == 0
    assert "ran 30 ticks" in capsys.readouterr().err
    rec = load_recording(tmp_path / "demo")
    assert rec.ticks == 30 and rec["acc.y"].shape == (30, 2)
    np.testing.assert_allclose(rec["acc.y"][-1], [15.0, 30.0])   # 30 ticks of 0.5 * [1, 2]


def test_run_set_seed_and_signals(tmp_path):
    out = tmp_path / "r"
    assert main(["run", str(DEMO), "--ticks", "5", "-q", "--set", "acc.gain=2", "--seed", "4",
                 "--signals", "acc.*,noise.y", "--record", str(out)]) == 0
    rec = load_recording(out)
    assert set(rec) == {"acc.y", "noise.y"}
    np.testing.assert_allclose(rec["acc.y"][0], [2.0, 4.0])
    assert rec.meta["seed"] == 4 and rec.meta["params"]["acc"]["gain"] == 2.0


def test_run_a_module_that_raises_exits_1_and_keeps_the_recording(write, tmp_path, plugin_file, capsys):
    g = write("g.yaml", f"""
        plugins: [{plugin_file}]
        modules:
          f: {{class: FailAt, params: {{at: 12}}}}
        record: [f.y]
    """)
    rc = main(["run", str(g), "--ticks", "50", "-q", "--record", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert rc == 1
    assert "module 'f' (FailAt) raised at tick 12: ValueError: boom" in err and "Traceback" not in err
    assert load_recording(tmp_path / "r").ticks == 12
    rc = main(["--debug", "run", str(g), "--ticks", "50", "-q"])
    assert rc == 1 and "Traceback" in capsys.readouterr().err


def test_record_pattern_matching_nothing_is_a_warning(write, tmp_path, capsys):
    g = write("g.yaml", """
        modules:
          c: {class: Counter}
        record: [c.y, nothing.*]
    """)
    assert main(["run", str(g), "--ticks", "3", "-q", "--record", str(tmp_path / "r")]) == 0
    err = capsys.readouterr().err
    assert "warning:" in err and "g.yaml:3" in err and "'nothing.*' matches no output" in err


def test_record_directory_that_is_not_a_recording_is_refused(write, tmp_path, capsys):
    g = write("g.yaml", "modules:\n  c: {class: Counter}\nrecord: [c.y]\n")
    precious = tmp_path / "thesis"
    precious.mkdir()
    (precious / "chapter1.tex").write_text("years of work")
    assert main(["run", str(g), "--ticks", "3", "-q", "--record", str(precious)]) == 2
    assert "exists and is not a recording" in capsys.readouterr().err
    assert (precious / "chapter1.tex").read_text() == "years of work"
    assert main(["run", str(g), "--ticks", "3", "-q", "--record", str(precious), "--overwrite"]) == 0
    assert load_recording(precious).ticks == 3
    # an existing recording is replaced without --overwrite
    assert main(["run", str(g), "--ticks", "5", "-q", "--record", str(precious)]) == 0
    assert load_recording(precious).ticks == 5


def test_bad_ticks_option(capsys):
    assert main(["run", str(DEMO), "--ticks", "0", "-q"]) == 2
    assert "ticks must be a positive integer" in capsys.readouterr().err


def test_validate_prints_the_schedule(capsys):
    assert main(["validate", str(DEMO)]) == 0
    out = capsys.readouterr().out
    assert "schedule" in out and "acc (Accumulate)" in out and "echo.y -> mix.b (delay 1)" in out
    assert out.index("src (Constant)") < out.index("acc (Accumulate)") < out.index("mix (Sum)")


def test_modules_and_describe(capsys):
    assert main(["modules"]) == 0
    out = capsys.readouterr().out
    assert "Constant" in out and "Noise" in out and "built-in" in out
    assert main(["describe", "Noise"]) == 0
    out = capsys.readouterr().out
    assert "outputs:" in out and "(size,)" in out and "distribution" in out and "gaussian" in out
    assert main(["describe", "Nois"]) == 2
    assert "did you mean 'Noise'" in capsys.readouterr().err


def test_graph_drawing_formats(tmp_path):
    for suffix in (".dot", ".mmd", ".png"):
        out = tmp_path / f"g{suffix}"
        assert main(["graph", str(DEMO), "-o", str(out)]) == 0
        assert out.stat().st_size > 0
    dot = (tmp_path / "g.dot").read_text()
    assert "acc -> mix" in dot and "style=dashed" in dot          # the delayed edge is marked
    mmd = (tmp_path / "g.mmd").read_text()
    assert mmd.startswith("flowchart") and "-.->" in mmd


def test_group_clusters_in_drawings(write, tmp_path):
    write("inner.yaml", "modules:\n  c: {class: Constant}\n")
    g = write("top.yaml", "modules:\n  s1: {graph: inner.yaml}\n  s2: {graph: inner.yaml}\n")
    out = tmp_path / "g.dot"
    assert main(["graph", str(g), "-o", str(out)]) == 0
    text = out.read_text()
    assert "subgraph cluster_s1" in text and "subgraph cluster_s2" in text


def test_schema_validates_the_shipped_graphs():
    import jsonschema
    import yaml
    proc = subprocess.run([sys.executable, "-m", "ikaros_py.cli", "schema"], capture_output=True, text=True)
    assert proc.returncode == 0
    schema = json.loads(proc.stdout)
    graphs = sorted((ROOT / "graphs").rglob("*.yaml"))
    assert graphs
    for path in graphs:
        jsonschema.validate(yaml.safe_load(path.read_text()), schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"modles": {}}, schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"modules": {"a": {"class": "Constant", "graph": "x.yaml"}}}, schema)


def test_help_on_every_command():
    for cmd in ([], ["run"], ["validate"], ["modules"], ["describe"], ["check"], ["graph"], ["plot"], ["sweep"],
                ["schema"]):
        proc = subprocess.run([sys.executable, "-m", "ikaros_py.cli", *cmd, "--help"],
                              capture_output=True, text=True)
        assert proc.returncode == 0 and "usage:" in proc.stdout


def test_console_script_is_installed():
    proc = subprocess.run(["ikaros-py", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and "ikaros-py" in proc.stdout


def test_module_reference_in_docs_is_up_to_date(capsys):
    assert main(["describe", "--all", "--markdown"]) == 0
    generated = capsys.readouterr().out
    shipped = (ROOT / "docs" / "modules.md").read_text()
    assert generated == shipped, "regenerate: ikaros-py describe --all --markdown > docs/modules.md"
    assert "## AttentiveTracker" in shipped and "| `matching_radius` |" in shipped


def test_describe_markdown_lists_declared_state_like_describe(capsys):
    from ikaros_py.module import declared_state
    from ikaros_py.plugins import Registry
    assert main(["describe", "AttentiveTracker", "--markdown"]) == 0
    md = capsys.readouterr().out
    held = declared_state(Registry().get("AttentiveTracker"))
    assert "| state (saved with --save-state and checkpoints" in md
    for name, p in held.items():                   # every State attribute, with its doc
        assert f"| `{name}` | {p.doc.replace('|', chr(92) + '|')} |" in md
    assert "`memory`" in md and "`_wm`" in md


def test_realtime_paces_ticks_to_tick_duration(write):
    import time
    g = write("g.yaml", "tick_duration: 0.05\nmodules:\n  c: {class: Counter}\n")
    t0 = time.perf_counter()
    assert main(["run", str(g), "--ticks", "12", "--realtime", "-q"]) == 0
    assert time.perf_counter() - t0 >= 0.55          # 12 ticks of 50 ms: never faster than real time
