"""Honest real time: --realtime / --speed keep ticks on the wall clock and report falling behind."""
from pathlib import Path

import numpy as np

from ikaros_py import load_recording
from ikaros_py.cli import main

SLOW = Path(__file__).parent / "plugins" / "slow_tick.py"


def slow_graph(write, dt, **params):
    values = ", ".join(f"{k}: {v}" for k, v in params.items())
    return write("slow.yaml", f"""
        tick_duration: {dt}
        plugins: [{SLOW}]
        modules:
          slow: {{class: SlowTick, params: {{{values}}}}}
        record: [slow.wall]
    """)


def assert_never_ahead(wall, period):
    """Tick k never starts before k periods after tick 0 started (one period of slack for
    tick 0's own start)."""
    k = np.arange(len(wall))
    ahead = (wall - wall[0]) - (k - 1) * period
    assert (ahead >= 0).all(), f"ticks ran ahead of the wall clock: {ahead.min():.4f} s at tick {ahead.argmin()}"


def test_a_run_that_cannot_keep_up_says_so_once_and_records_the_lag(write, tmp_path, capsys):
    g = slow_graph(write, 0.02, seconds=0.1, first=5, last=14)
    out = tmp_path / "r"
    assert main(["run", str(g), "--ticks", "25", "--realtime", "--record", str(out)]) == 0
    err = capsys.readouterr().err
    assert err.count("cannot keep up") == 1, err
    assert "1x real time" in err and "behind the wall clock since tick" in err
    assert "lag 0." in err or "lag 1." in err          # the progress line shows the lag
    assert "behind real time on" in err                 # and the summary line
    rec = load_recording(out)
    rt = rec.meta["realtime"]
    assert rt["speed"] == 1.0 and rt["tick_duration"] == 0.02
    # tick 5 alone sleeps 0.1 s of a 0.02 s tick: at least 0.08 s behind, whatever the load
    assert rt["max_lag_seconds"] > 0.05
    assert rt["late_ticks"] >= 5 and rt["first_late_tick"] <= 5
    assert_never_ahead(rec["slow.wall"][:, 0], 0.02)


def test_speed_paces_at_a_multiple_of_real_time_and_never_faster(write, tmp_path, capsys):
    g = slow_graph(write, 0.04, seconds=0.0)
    out = tmp_path / "r"
    assert main(["run", str(g), "--ticks", "24", "--speed", "4", "-q", "--record", str(out)]) == 0
    rec = load_recording(out)
    assert rec.meta["realtime"]["speed"] == 4.0
    wall = rec["slow.wall"][:, 0]
    assert_never_ahead(wall, 0.01)
    assert wall[-1] - wall[0] >= 22 * 0.01        # 24 ticks at 4x of 40 ms
    assert rec.meta["seconds"] >= 24 * 0.01


def test_a_run_that_keeps_up_reports_no_late_ticks_in_meta(write, tmp_path, capsys):
    g = slow_graph(write, 0.05, seconds=0.0)
    out = tmp_path / "r"
    assert main(["run", str(g), "--ticks", "6", "--realtime", "-q", "--record", str(out)]) == 0
    rt = load_recording(out).meta["realtime"]
    assert set(rt) >= {"max_lag_seconds", "late_ticks", "first_late_tick"}
    assert (rt["late_ticks"] == 0) == (rt["first_late_tick"] is None) and rt["max_lag_seconds"] >= 0


def test_bad_speed_is_one_line_exit_2(write, capsys):
    g = slow_graph(write, 0.05, seconds=0.0)
    for bad in ("0", "-1", "nan", "inf"):
        assert main(["run", str(g), "--ticks", "2", "--speed", bad, "-q"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("--speed: speed must be a positive number") and err.count("\n") == 1


def test_set_reaches_the_graph_keys(write, tmp_path, capsys):
    g = slow_graph(write, 0.05, seconds=0.0)
    out = tmp_path / "r"
    assert main(["run", str(g), "--set", "tick_duration=0.01", "--set", "ticks=7", "-q",
                 "--record", str(out)]) == 0
    rec = load_recording(out)
    assert rec.ticks == 7 and rec.meta["tick_duration"] == 0.01
    assert main(["run", str(g), "--set", "tick_duration=1e-3", "--set", "ticks=3", "--realtime", "-q",
                 "--record", str(out)]) == 0
    assert load_recording(out).meta["realtime"]["tick_duration"] == 0.001
    # --ticks still wins over the graph's ticks, set or not
    assert main(["run", str(g), "--set", "ticks=7", "--ticks", "2", "-q", "--record", str(out)]) == 0
    assert load_recording(out).ticks == 2


def test_set_of_a_graph_key_gets_the_checks_of_a_file(write, capsys):
    g = slow_graph(write, 0.05, seconds=0.0)
    for item, what in [("tick_duration=0", "'tick_duration' must be a positive number of seconds"),
                       ("tick_duration=fast", "'tick_duration' must be a positive number of seconds"),
                       ("tick_duration=.inf", "'tick_duration' must be a positive number of seconds"),
                       ("ticks=2.5", "'ticks' must be a positive integer"),
                       ("ticks=-3", "'ticks' must be a positive integer"),
                       ("ticks=[1", "'ticks' must be a positive integer")]:
        assert main(["run", str(g), "--set", item, "-q"]) == 2
        err = capsys.readouterr().err
        assert err == f"--set: {what}, got {err.split(', got ', 1)[1]}" and f"(--set {item})" in err, err
        assert err.count("\n") == 1
    bad = write("bad.yaml", "tick_duration: 0\nmodules:\n  c: {class: Counter}\n")
    assert main(["run", str(bad), "-q"]) == 2
    assert capsys.readouterr().err.startswith(f"{bad}:1: 'tick_duration' must be a positive number")
