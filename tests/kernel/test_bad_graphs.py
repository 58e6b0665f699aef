"""Every bad graph in tests/kernel/bad_graphs/ gives exit 2 and one line `file:line: message`.

Each file says what it expects in its first comment lines:
  # expect-line: N        the line the message must point at
  # expect-file: PATH     (optional) the file it points at, relative to bad_graphs/
  # expect-where: --set   (instead of a file) for command-line problems
  # expect: a, b, c       fragments that must all appear in the message
  # args: ...             extra command-line arguments
  # expect-warning-line: N  not an error: the run goes on (exit 0) with a warning at line N
  # record-into: occupied   --record names a directory that holds someone's files
  # expect-where: RECORD    the message starts with that record directory
"""
import shlex
from pathlib import Path

import pytest

from ikaros_py.cli import main

BAD = Path(__file__).parent / "bad_graphs"
CASES = sorted(p.name for p in BAD.glob("*.yaml"))


def expectations(path: Path) -> dict:
    exp = {"expect": [], "args": []}
    for line in path.read_text().splitlines():
        if not line.startswith("# "):
            break
        key, _, value = line[2:].partition(":")
        value = value.strip()
        if key == "expect":
            exp["expect"] += [v.strip() for v in value.split(", ")]
        elif key == "args":
            exp["args"] = shlex.split(value)
        else:
            exp[key] = value
    return exp


def test_every_case_declares_what_it_expects():
    assert len(CASES) >= 30
    for name in CASES:
        exp = expectations(BAD / name)
        assert exp["expect"], name
        assert {"expect-line", "expect-where", "expect-warning-line"} & set(exp), name


def commands(name):
    """Load-time cases go through `validate` and `run --record`; run-time ones through `run`."""
    exp = expectations(BAD / name)
    return ["run"] if {"record-into", "expect-warning-line"} & set(exp) else ["validate", "run"]


@pytest.mark.parametrize("name,command", [(n, c) for n in CASES for c in commands(n)])
def test_bad_graph_is_reported_with_file_and_line(name, command, capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(BAD)
    exp = expectations(BAD / name)
    record = tmp_path / "rec"
    if "record-into" in exp:
        record.mkdir()
        (record / "notes.txt").write_text("someone's data")
    extra = ["--record", str(record), "-q", "--ticks", "2"] if command == "run" else []
    rc = main([command, name] + exp["args"] + extra)
    err = capsys.readouterr().err
    if "expect-warning-line" in exp:
        assert rc == 0, err
        assert f"{name}:{exp['expect-warning-line']}: " in err, err
        assert all(f in err for f in exp["expect"]), err
        return
    if "record-into" in exp:
        assert sorted(p.name for p in record.iterdir()) == ["notes.txt"]   # untouched
    else:
        assert not record.exists()                   # nothing written but what was asked for
    lines = [line for line in err.splitlines() if not line.startswith("warning:")]
    assert rc == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    msg = lines[0]
    if "expect-where" in exp:
        assert msg.startswith(str(record) if exp["expect-where"] == "RECORD" else exp["expect-where"]), msg
    else:
        file = exp.get("expect-file", name)
        assert msg.startswith(f"{file}:{exp['expect-line']}: "), msg
    for fragment in exp["expect"]:
        assert fragment in msg, f"{fragment!r} not in {msg!r}"
