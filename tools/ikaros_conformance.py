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
root has no ``stop`` (set up, no tick), ``${TEST_DIR}`` in cli_args the file's folder.

A file is *unsupported* (not run, the reason given) when it needs what ikaros-py does not
provide: a module class it lacks (Ikaros's test modules), the web UI (``http_requests``,
``webui_port``), command-line options (``cli_args``), checks on written files
(``expected_file_*``, ``initial_file``), Ikaros's persistent state or user-data folder
(``-L``/``-W``/``-u`` in ``cli_args``), Ikaros's check sum (``Check Sum`` expected in the
output), or a run without end (``stop="-1"``).

Per file: ``PASS`` / ``FAIL`` (and why) / ``UNSUPPORTED`` (and why); then the counts.
Exit status 0 when no file fails.
"""
from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from pathlib import Path

UNSUPPORTED_ATTRS = {
    "http_requests": "needs the Ikaros web UI (http_requests)",
    "webui_port": "needs the Ikaros web UI (webui_port)",
    "expected_file_exists": "checks files the run writes (expected_file_exists)",
    "expected_file_not_exists": "checks files the run writes (expected_file_not_exists)",
    "expected_files_identical": "checks files the run writes (expected_files_identical)",
    "expected_file_contains": "checks files the run writes (expected_file_contains)",
    "initial_file": "needs a file prepared before the run (initial_file)",
}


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
    if any(a.startswith("-u") for a in args):      # Ikaros's user-data folder (files read there); ours: the record
        return "needs Ikaros's user-data folder (-u in cli_args)"
    expected = " ".join(root.attrs.get(k, "") for k in ("expected_output_contains", "expected_output_once"))
    if "Check Sum" in expected:
        return "needs Ikaros's check sum of all parameters (check_sum)"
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


def judge(root, code: int, output: str) -> tuple[bool, str]:
    """kernel_test.py's verdict (exit 2 for bad input agrees with Ikaros's 1)."""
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
    return True, ""


def ikaros_argv(path: Path, root) -> list:
    """The command line kernel_test.py gives the Ikaros binary for this file (without the binary):
    ``[cli_args...] -b FILE``, with ``-s0`` first when the root has no ``stop``."""
    argv = ["-b", str(path)]
    cli_args = root.attrs.get("cli_args")
    if cli_args is not None:
        argv[0:0] = [a.replace("${TEST_DIR}", str(path.parent)) for a in shlex.split(cli_args)]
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", nargs="?", help="a folder of Ikaros kernel-test files (test*.ikg)")
    ap.add_argument("--json", help="also write the per-file results to this JSON file")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds a file may run (default 60)")
    ap.add_argument("--only", nargs="*", default=None, help="run only these file names")
    ap.add_argument("--verbose", action="store_true", help="print the output of failing files")
    ap.add_argument("--run-one", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.run_one is not None:
        return run_one(args.run_one)
    if not args.dir:
        ap.error("give DIR")

    from ikaros_py.errors import GraphError
    from ikaros_py.graph.ikg import parse_xml
    from ikaros_py.plugins import Registry
    registry = Registry()
    folder = Path(args.dir)
    files = sorted(p for p in folder.iterdir() if p.name.startswith("test") and p.suffix.lower() == ".ikg")
    if args.only:
        files = [p for p in files if p.name in set(args.only)]
    results = []
    for path in files:
        try:
            root = parse_xml(path.read_text(encoding="utf-8"), str(path))
        except (GraphError, UnicodeDecodeError) as exc:
            root = None
            parse_error = str(exc)
        if root is None:
            results.append({"file": path.name, "result": "UNSUPPORTED",
                            "why": f"the root attributes cannot be read: {parse_error}"})
            print(f"UNSUPPORTED  {path.name}  ({results[-1]['why']})", flush=True)
            continue
        why = unsupported_reason(path, root, registry)
        if why:
            results.append({"file": path.name, "result": "UNSUPPORTED", "why": why})
            print(f"UNSUPPORTED  {path.name}  ({why})", flush=True)
            continue
        try:
            proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--run-one",
                                   *ikaros_argv(path, root)], capture_output=True, text=True, timeout=args.timeout,
                                  cwd=str(path.parent))
            code, output = proc.returncode, proc.stdout + proc.stderr
        except subprocess.TimeoutExpired:
            code, output = None, ""
        if code is None:
            ok, why = False, f"timed out after {args.timeout:g} s"
        else:
            ok, why = judge(root, code, output)
        results.append({"file": path.name, "result": "PASS" if ok else "FAIL", "why": why})
        print(f"{'PASS' if ok else 'FAIL'}  {path.name}" + (f"  ({why})" if why else ""), flush=True)
        if args.verbose and not ok:
            print("    " + output.replace("\n", "\n    ")[-2000:])
    counts = {k: sum(r["result"] == k for r in results) for k in ("PASS", "FAIL", "UNSUPPORTED")}
    print(f"\n{len(results)} files: {counts['PASS']} pass, {counts['FAIL']} fail, "
          f"{counts['UNSUPPORTED']} unsupported")
    if args.json:
        Path(args.json).write_text(json.dumps({"counts": counts, "files": results}, indent=1) + "\n")
    return 1 if counts["FAIL"] else 0


if __name__ == "__main__":
    sys.exit(main())
