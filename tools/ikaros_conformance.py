#!/usr/bin/env python3
"""Run a folder of Ikaros kernel-test files (``test*.ikg``) through ikaros-py.

    python tools/ikaros_conformance.py DIR [--json OUT] [--timeout S] [--only NAME ...]

Each file is judged as Ikaros's own ``Source/Kernel/UnitTesting/KernelTests/kernel_test.py``
judges it, from the root group's attributes: the exit code must be ``expected_exit``
(default 0; our 2 for bad input counts as agreeing with Ikaros's 1), every text of
``expected_output_contains`` (``||``-separated) must be in stdout+stderr, none of
``expected_output_not_contains``, ``expected_output_once``/``_twice`` exactly 1/2 times.
Each file runs through ikaros-py's Ikaros command line (``ikaros_py/ikaros_cli.py``) with the
arguments kernel_test.py gives the binary: ``[cli_args...] -b FILE``, ``-s0`` first when the
root has no ``stop`` (set up, no tick).

Files the run writes are judged as kernel_test.py judges them (``expected_file_exists``,
``expected_file_not_exists``, ``expected_files_identical``, ``expected_file_contains`` /
``_not_contains`` over the expected files, ``initial_file`` written first). kernel_test.py runs
from the Ikaros root, so those paths are relative to it, Ikaros writes into its ``UserData``
and ``${IKAROS_ROOT}``, ``${TEST_DIR}``, ``${USER_DATA}`` name those folders. Here the root is a
scratch folder (removed afterwards) holding a copy of DIR at the place DIR has in Ikaros's tree
(``Source/Kernel/UnitTesting/KernelTests``); each file runs there, from the root, with
``-u<root>/UserData`` added unless its cli_args give ``-u`` (ikaros-py writes files only where
it is told: Ikaros's UserData default is its own folder).

A file is *unsupported* (not run, the reason given) when it needs what ikaros-py does not
provide: a module class it lacks (Ikaros's test modules), the web UI (``http_requests``,
``webui_port``), Ikaros's persistent state (``-L``/``-W`` in ``cli_args``), or a run without
end (``stop="-1"``). A root's ``check_sum`` is checked by the run, as Ikaros checks it.

Per file: ``PASS`` / ``FAIL`` (and why) / ``UNSUPPORTED`` (and why); then the counts.
Exit status 0 when no file fails.
"""
from __future__ import annotations

import argparse
import json
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

UNSUPPORTED_ATTRS = {
    "http_requests": "needs the Ikaros web UI (http_requests)",
    "webui_port": "needs the Ikaros web UI (webui_port)",
}

# Where kernel_test.py's folder sits inside Ikaros's tree (its default binary is ../../../../Bin/ikaros).
TEST_DIR_IN_TREE = Path("Source/Kernel/UnitTesting/KernelTests")
FILE_KEYS = ("expected_file_exists", "expected_file_not_exists", "expected_files_identical",
             "expected_file_contains", "expected_file_not_contains", "initial_file", "initial_file_contents")


def split_expected(value):
    """kernel_test.py's split_expected_text: ``||``-separated, empty items dropped."""
    if not value:
        return []
    return [item for item in value.split("||") if item]


def _classes(el, base: Path, seen: set) -> set:
    """Every class name a group uses (through inline and external groups)."""
    from ikaros_py.graph.ikg import parse_xml
    names = set()
    for child in el.children:
        if child.tag.startswith("_"):
            continue
        if child.tag == "module" and "class" in child.attrs:
            names.add(child.attrs["class"].strip())
        if child.tag == "group":
            ext = child.attrs.get("external")
            if ext:
                path = (base / ext).resolve()
                if path.is_file() and path not in seen:
                    seen.add(path)
                    try:
                        names |= _classes(parse_xml(path.read_text(), str(path)), path.parent, seen)
                    except Exception:
                        pass                 # the run reports a bad external file
            names |= _classes(child, base, seen)
    return names


def _known(registry, name) -> bool:
    from ikaros_py.errors import GraphError
    try:
        registry.get(name)
        return True
    except GraphError:
        return False


def unsupported_reason(path: Path, root, registry) -> str | None:
    for attr, why in UNSUPPORTED_ATTRS.items():
        if attr in root.attrs:
            return why
    args = shlex.split(root.attrs.get("cli_args", ""))
    state = [a for a in args if a[:2] in ("-L", "-W")]
    if state:
        return f"needs Ikaros's persistent state files ({state[0][:2]} in cli_args)"
    if root.attrs.get("stop", "").strip() == "-1":
        return "runs until stopped (stop=-1)"
    missing = []
    for name in sorted(_classes(root, path.parent, set())):
        if name.startswith("@") or "@" in name:
            continue                     # indirection: resolved (or reported) by the run
        if not (_known(registry, "ikaros." + name) or _known(registry, name)):
            missing.append(name)
    if missing:
        return "module classes ikaros-py lacks: " + ", ".join(missing)
    return None


def judge(root, code: int, output: str, cwd: Path | None = None) -> tuple[bool, str]:
    """kernel_test.py's verdict (exit 2 for bad input agrees with Ikaros's 1), files included:
    their paths (already expanded) are relative to ``cwd``, the folder the run ran from."""
    expected_exit = int(root.attrs.get("expected_exit", "0"))
    if not (code == expected_exit or (expected_exit == 1 and code == 2)):
        last = output.strip().split("\n")[-1] if output.strip() else ""
        return False, f"exit={code}, expected={expected_exit}" + (f": {last}" if last else "")
    for text in split_expected(root.attrs.get("expected_output_contains")):
        if text not in output:
            return False, f"missing output: {text}"
    for text in split_expected(root.attrs.get("expected_output_not_contains")):
        if text in output:
            return False, f"unexpected output: {text}"
    for key, n in (("expected_output_once", 1), ("expected_output_twice", 2)):
        for text in split_expected(root.attrs.get(key)):
            if output.count(text) != n:
                return False, f"output count for {text!r} is {output.count(text)}; expected {n}"
    return judge_files(root, Path.cwd() if cwd is None else cwd)


def _paths(root, key, cwd: Path) -> list:
    return [cwd / item for item in split_expected(root.attrs.get(key))]


def judge_files(root, cwd: Path) -> tuple[bool, str]:
    """kernel_test.py's file checks, in its order: exists, not exists, identical, contains."""
    def shown(path):
        return str(path.relative_to(cwd)) if path.is_relative_to(cwd) else str(path)
    expected = _paths(root, "expected_file_exists", cwd)
    for path in expected:
        if not path.exists():
            return False, f"missing file: {shown(path)}"
    for path in _paths(root, "expected_file_not_exists", cwd):
        if path.exists() or path.is_symlink():
            return False, f"unexpected file: {shown(path)}"
    identical = _paths(root, "expected_files_identical", cwd)
    for path in identical:
        if not path.exists():
            return False, f"missing file for identity check: {shown(path)}"
    for path in identical[1:]:
        if path.read_bytes() != identical[0].read_bytes():
            return False, f"file differs from {shown(identical[0])}: {shown(path)}"
    wanted = split_expected(root.attrs.get("expected_file_contains"))
    unwanted = split_expected(root.attrs.get("expected_file_not_contains"))
    contents = "\n".join(p.read_text(errors="replace") for p in expected if p.exists()) \
        if wanted or unwanted else ""
    for text in wanted:
        if text not in contents:
            return False, f"missing file content: {text}"
    for text in unwanted:
        if text in contents:
            return False, f"unexpected file content: {text}"
    return True, ""


def expand(value: str, ikaros_root: Path, test_dir: Path) -> str:
    """kernel_test.py's expand_test_paths: ``${IKAROS_ROOT}``, ``${TEST_DIR}``, ``${USER_DATA}``."""
    for key, path in (("${IKAROS_ROOT}", ikaros_root), ("${TEST_DIR}", test_dir),
                      ("${USER_DATA}", ikaros_root / "UserData")):
        value = value.replace(key, str(path))
    return value


def prepare_files(root, cwd: Path) -> None:
    """What kernel_test.py does before a run: remove the files it will check, write ``initial_file``."""
    paths = []
    for key in ("expected_file_exists", "expected_file_not_exists", "expected_files_identical", "initial_file"):
        paths += [p for p in _paths(root, key, cwd) if p not in paths]
    for path in paths:
        if path.is_symlink() or path.is_file():
            path.unlink()
        elif path.is_dir():
            path.rmdir()
    initial = root.attrs.get("initial_file")
    if initial:
        target = cwd / initial
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(root.attrs.get("initial_file_contents", ""), encoding="utf-8")


def ikaros_commit(folder: Path) -> str | None:
    """The commit of the Ikaros checkout holding ``folder`` (None when it is not a git checkout)."""
    try:
        proc = subprocess.run(["git", "-C", str(folder), "log", "-1", "--format=%h (%cs)"],
                              capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return proc.stdout.strip() or None if proc.returncode == 0 else None


def ikaros_argv(path: Path, root, ikaros_root: Path | None = None) -> list:
    """The command line kernel_test.py gives the Ikaros binary for this file (without the binary):
    ``[cli_args...] -b FILE``, with ``-s0`` first when the root has no ``stop``; and, with
    ``ikaros_root``, ``-u<ikaros_root>/UserData`` first unless cli_args give ``-u`` (Ikaros's
    default user-data folder, where its OutputFile writes)."""
    argv = ["-b", str(path)]
    cli_args = root.attrs.get("cli_args")
    if cli_args is not None:
        base = ikaros_root if ikaros_root is not None else path.parent
        argv[0:0] = [expand(a, base, path.parent) for a in shlex.split(cli_args)]
    if ikaros_root is not None and not any(a.startswith("-u") for a in argv[:-1]):
        argv.insert(0, f"-u{ikaros_root / 'UserData'}")
    if root.attrs.get("stop") is None:
        argv.insert(0, "-s0")
    return argv


def run_one(argv: list) -> int:
    """Run ikaros-py's Ikaros command line (``ikaros_py/ikaros_cli.py``) on ``argv``, as the
    binary would be run: exit 2 with one located line for bad input, 1 for a failing module."""
    from ikaros_py import ikaros_cli
    code = ikaros_cli.main(argv)
    sys.stdout.flush()
    return code


def run_file(path: Path, ikaros_root: Path, registry, args) -> dict:
    """Judge one kernel-test file (inside the scratch Ikaros root); prints its line."""
    from ikaros_py.errors import GraphError
    from ikaros_py.graph.ikg import parse_xml
    try:
        root = parse_xml(path.read_text(encoding="utf-8"), str(path))
    except (GraphError, UnicodeDecodeError) as exc:
        why = f"the root attributes cannot be read: {exc}"
        print(f"UNSUPPORTED  {path.name}  ({why})", flush=True)
        return {"file": path.name, "result": "UNSUPPORTED", "why": why}
    why = unsupported_reason(path, root, registry)
    if why:
        print(f"UNSUPPORTED  {path.name}  ({why})", flush=True)
        return {"file": path.name, "result": "UNSUPPORTED", "why": why}
    for key, value in list(root.attrs.items()):
        if key != "cli_args":
            root.attrs[key] = expand(value, ikaros_root, path.parent)
    prepare_files(root, ikaros_root)
    try:
        proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--run-one",
                               *ikaros_argv(path, root, ikaros_root)], capture_output=True, text=True,
                              timeout=args.timeout, cwd=str(ikaros_root))
        code, output = proc.returncode, proc.stdout + proc.stderr
    except subprocess.TimeoutExpired:
        code, output = None, ""
    if code is None:
        ok, why = False, f"timed out after {args.timeout:g} s"
    else:
        ok, why = judge(root, code, output, ikaros_root)
    print(f"{'PASS' if ok else 'FAIL'}  {path.name}" + (f"  ({why})" if why else ""), flush=True)
    if args.verbose and not ok:
        print("    " + output.replace("\n", "\n    ")[-2000:])
    return {"file": path.name, "result": "PASS" if ok else "FAIL", "why": why}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", nargs="?", help="a folder of Ikaros kernel-test files (test*.ikg)")
    ap.add_argument("--json", help="also write the per-file results to this JSON file")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds a file may run (default 60)")
    ap.add_argument("--only", nargs="*", default=None, help="run only these file names")
    ap.add_argument("--verbose", action="store_true", help="print the output of failing files")
    ap.add_argument("--commit", help="the Ikaros commit DIR comes from, for the report (default: asked of git)")
    ap.add_argument("--run-one", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.run_one is not None:
        return run_one(args.run_one)
    if not args.dir:
        ap.error("give DIR")

    from ikaros_py.plugins import Registry
    registry = Registry()
    folder = Path(args.dir).resolve()
    files = sorted(p for p in folder.iterdir() if p.name.startswith("test") and p.suffix.lower() == ".ikg")
    if args.only:
        files = [p for p in files if p.name in set(args.only)]
    commit = args.commit or ikaros_commit(folder)
    print(f"Ikaros kernel tests in {folder}, commit {commit or 'unknown (not a git checkout; --commit names it)'}",
          flush=True)
    with tempfile.TemporaryDirectory(prefix="ikaros_conformance_") as scratch:
        ikaros_root = Path(scratch)
        test_dir = ikaros_root / TEST_DIR_IN_TREE
        shutil.copytree(folder, test_dir, symlinks=True)      # the runs write into the copy, never into DIR
        (ikaros_root / "UserData").mkdir()
        results = [run_file(test_dir / p.name, ikaros_root, registry, args) for p in files]
    counts = {k: sum(r["result"] == k for r in results) for k in ("PASS", "FAIL", "UNSUPPORTED")}
    print(f"\n{len(results)} files: {counts['PASS']} pass, {counts['FAIL']} fail, "
          f"{counts['UNSUPPORTED']} unsupported (Ikaros commit {commit or 'unknown'})")
    if args.json:
        Path(args.json).write_text(json.dumps({"commit": commit, "counts": counts, "files": results},
                                              indent=1) + "\n")
    return 1 if counts["FAIL"] else 0


if __name__ == "__main__":
    sys.exit(main())
