"""Ikaros's own command line for a model file: ``ikaros-py [options] [name=value...] FILE.ikg``.

So that a script which starts the Ikaros binary can start ikaros-py instead
(``Source/Kernel/main.cc`` and ``options.h`` in Ikaros 3 define these options):

- ``-b`` batch: run without waiting and exit when the run ends (no server unless ``-w``);
- ``-sN`` stop after tick N (``-s0``: set up, run nothing); default the root's ``stop``;
- ``-wPORT`` serve Ikaros's HTTP routes (``view/ikaros_routes.py``) on PORT (default 8000),
  paused until ``/play``, ``/step`` or ``/realtime`` unless ``-S``, ``-r`` or ``start="true"``;
- ``-r`` real time (implies ``-S``); ``-S`` start at once; ``-dSECONDS`` tick duration;
- ``-BADDR`` the address to listen on (default 127.0.0.1; off loopback a token is required,
  ``-aPASSWORD`` gives it, as ``--token`` does for the page); ``-uDIR`` Ikaros's user-data
  folder: created if missing, the run's record directory (where OutputFile writes) and, as
  Ikaros makes it the working directory, where relative files are read from (InputFile)
  while the model loads and runs. Without ``-u`` a file a model writes needs a path given
  on the command line (Ikaros's default, its own ``UserData``, has no counterpart here);
- ``name=value`` sets a root attribute (a graph parameter, as ``--set`` does);
- ``-i`` (or the root's ``info="true"``) lists every module parameter after set-up, as Ikaros's
  ``ListParameters`` does (``\tRoot.Module.param: value``);
- the root's ``check_sum`` is checked after set-up as Ikaros's kernel checks it
  (``ikaros_checksum.py``): ``Correct Check Sum: N``, or exit 2 with Ikaros's "Incorrect Check Sum";
- ``-t`` threads, ``-p`` python, ``-A`` agent, ``-H`` are accepted and ignored.

Option values may be attached (``-s10``) or follow (``-s 10``), as Ikaros takes them.
Exit codes are this project's: 0 done (``/quit`` too), 1 a module failed, 2 bad input
(Ikaros exits 1 for bad input as well).
"""
from __future__ import annotations

import math
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from .errors import GraphError, RunError, Stopped
from .workdir import working_directory

EXIT_OK, EXIT_RUN, EXIT_INPUT = 0, 1, 2
DEFAULT_PORT = 8000                 # Ikaros's -w default

# short name -> (long name, takes a value, help) as Ikaros's ConfigureOptions declares them
OPTIONS = {
    "b": ("batch_mode", False, "start automatically and quit when execution terminates; no server unless -w"),
    "d": ("tick_duration", True, "duration of each tick (s)"),
    "i": ("info", False, "list the parameters after set-up"),
    "r": ("real_time", False, "run in real-time mode; implies -S"),
    "S": ("start", False, "start up automatically without waiting for commands over HTTP"),
    "s": ("stop", True, "stop after this tick (0: set up only)"),
    "p": ("python_executable", True, "ignored (Ikaros's Python-backed classes)"),
    "t": ("threads", True, "ignored (one thread runs the ticks here)"),
    "u": ("user_data", True, "user-data folder: the record directory (OutputFile writes there) and the "
                             "working directory while the model runs (InputFile reads there)"),
    "w": ("webui_port", True, "port for the HTTP routes (default 8000)"),
    "B": ("bind_address", True, "address to listen on (default 127.0.0.1; elsewhere a token is required)"),
    "a": ("auth_password", True, "the token HTTP clients must give (required off loopback)"),
    "A": ("agent", True, "ignored"),
    "H": ("hide_toolbar", False, "ignored"),
    "L": ("load_state", False, "not supported: persistent state"),
    "W": ("save_state", False, "not supported: persistent state"),
    "h": ("help", False, "list command line options"),
}


def looks_like_ikaros(argv) -> bool:
    """Whether ``argv`` is Ikaros's command line: a ``*.ikg`` positional, no subcommand, no ``--`` option."""
    argv = list(argv)
    if not argv or any(a.startswith("--") for a in argv):
        return False
    has_model = any(a.endswith(".ikg") and not a.startswith("-") for a in argv)
    first = argv[0]
    return has_model and (first.startswith("-") or first.endswith(".ikg") or "=" in first)


@dataclass
class IkarosArgs:
    file: str | None = None
    options: dict = field(default_factory=dict)
    assignments: dict = field(default_factory=dict)


def parse(argv) -> IkarosArgs:
    """Ikaros's options.h rules: ``-Xvalue`` or ``-X value``, ``name=value``, one model file."""
    out = IkarosArgs()
    args = list(argv)
    i = 0
    while i < len(args):
        s = args[i]
        if "=" in s and not s.startswith("-"):
            name, _, value = s.partition("=")
            if not name:
                raise GraphError(f"'{s}': an assignment needs a name (name=value)", "command line")
            value = value.strip('"')
            if not value and any(long == name and takes for long, takes, _ in OPTIONS.values()):
                # Ikaros's options.h: an option set by name needs a value (its message)
                raise GraphError(f'Command-line option "{name}" requires a non-empty value', "command line")
            out.assignments[name] = value
        elif s.startswith("-") and len(s) > 1:
            key = s[1]
            if key not in OPTIONS:
                raise GraphError(f"unknown option '{s}' (Ikaros's options: "
                                 f"{' '.join('-' + k for k in OPTIONS)}; see -h)", "command line")
            _, takes, _ = OPTIONS[key]
            if len(s) > 2:
                if not takes:
                    raise GraphError(f"option -{key} takes no value, got '{s}'", "command line")
                out.options[key] = s[2:]
            elif takes:
                if i + 1 >= len(args) or args[i + 1] == "--" or _is_option(args[i + 1]):
                    raise GraphError(f"option -{key} needs a value (-{key}VALUE)", "command line")
                i += 1
                out.options[key] = args[i]
            else:
                out.options[key] = True
        else:
            if out.file is not None:
                raise GraphError(f"two model files given: '{out.file}' and '{s}'", "command line")
            out.file = s
        i += 1
    return out


def _is_option(text: str) -> bool:
    """Whether an argument is one of the options rather than a value (Ikaros's
    ``is_registered_option_argument``): ``-X`` alone, or ``-Xvalue`` of an option taking a
    value; so ``-a -banana`` gives -a the value ``-banana`` (-b takes none)."""
    if len(text) <= 1 or not text.startswith("-") or text[1] not in OPTIONS:
        return False
    return len(text) == 2 or OPTIONS[text[1]][1]


def _int_option(args, key, lo, hi) -> int | None:
    if key not in args.options:
        return None
    text = str(args.options[key]).strip()
    try:
        value = int(text)
    except ValueError:
        raise GraphError(f"-{key}{text}: expected an integer", "command line") from None
    if not lo <= value <= hi:
        raise GraphError(f"-{key}{text}: expected an integer from {lo} to {hi}", "command line")
    return value


def usage() -> str:
    lines = ["usage: ikaros-py [options] [variable=value] FILE.ikg   (Ikaros's command line)", ""]
    lines += [f"  -{k:<3} {name:<18} {text}" for k, (name, _, text) in OPTIONS.items()]
    lines += ["", "The project's own command line: ikaros-py --help"]
    return "\n".join(lines)


def main(argv) -> int:
    """Run a model as the Ikaros binary would; returns the exit code."""
    from .cli import _warn
    warnings.simplefilter("default")
    shown, warnings.showwarning = warnings.showwarning, _warn        # one "warning: ..." line each
    try:
        return _main(argv)
    finally:
        warnings.showwarning = shown


def _main(argv) -> int:
    try:
        args = parse(argv)
        if args.options.get("h"):
            print(usage())
            return EXIT_OK
        return _run(args)
    except GraphError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_INPUT
    except RunError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_RUN
    except Stopped as exc:
        print(f"{exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("stopped by SIGINT", file=sys.stderr)
        return 130
    except BrokenPipeError:                    # the reader went away (| head): not our error
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


def _run(args: IkarosArgs) -> int:
    for key in ("L", "W"):
        if key in args.options:
            raise GraphError(f"-{key} ({OPTIONS[key][0]}): persistent state files are not supported by ikaros-py",
                             "command line")
    if args.file is None:
        raise GraphError("no model file given (ikaros-py [options] FILE.ikg; -h lists the options)", "command line")
    if not Path(args.file).is_file():
        raise GraphError(f"model file '{args.file}' not found", args.file)
    stop = _int_option(args, "s", -1, 2**62)
    port = _int_option(args, "w", 0, 65535)
    overrides = dict(args.assignments)
    if "d" in args.options:
        text = str(args.options["d"])
        try:
            seconds = float(text)
        except ValueError:
            seconds = math.nan
        if not (math.isfinite(seconds) and seconds > 0):         # Ikaros's parse_tick_duration and its message
            raise GraphError(f'Invalid tick duration "{text}". Expected a finite positive number of seconds.',
                             "command line")
        overrides["tick_duration"] = seconds
    record = args.options.get("u")
    if record is not None:
        # Ikaros's main.cc makes the user-data folder the working directory: files its modules
        # read (InputFile) are found there too. Here only while this model loads and runs.
        record = Path(record).absolute()
        try:
            record.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise GraphError(f"-u{args.options['u']}: cannot create the folder: {exc.strerror or exc}",
                             "command line") from None
        file = str(Path(args.file).absolute())        # before the working directory changes
        with working_directory(record):
            return _run_model(args, file, overrides, stop, port, str(record))
    return _run_model(args, args.file, overrides, stop, port, None)


def _run_model(args, file, overrides, stop, port, record) -> int:
    from .graph.loader import load_graph
    from .runtime import Runtime
    graph = load_graph(file, overrides=overrides)
    if stop is None or stop < 0:            # the root's stop: 0 sets up only, -1 (or none) runs on
        root_stop = getattr(graph, "ikaros_stop", -1)
        stop = root_stop if root_stop >= 0 else None
    ticks = graph.ticks if stop is None else stop
    batch = bool(args.options.get("b"))
    realtime = bool(args.options.get("r"))
    start = batch or realtime or bool(args.options.get("S")) or bool(getattr(graph, "ikaros_start", False))
    rt = Runtime(graph, seed=0)
    if args.options.get("i") or str(graph.params.get("info", "")).lower() in ("true", "yes", "1"):
        print(parameter_listing(rt, root_name(file)), flush=True)
    if "check_sum" in graph.params:
        _check_sum(rt, file, graph.params["check_sum"])
    run = dict(record=record, signals=[], overwrite=True) if record else {}
    try:
        if ticks == 0:
            code = EXIT_OK                      # -s0: set up (init), run nothing
        elif batch and port is None:
            rt.run(ticks, realtime=realtime, **run)
            code = EXIT_OK
        else:
            code = _serve(rt, args, ticks, run, port if port is not None else DEFAULT_PORT, start, realtime)
    except BaseException:
        rt.close(on_error="warn")
        raise
    rt.close()
    return code


def _check_sum(rt, file, expected) -> None:
    """The root's ``check_sum``, checked as Ikaros's kernel checks it after set-up
    (ikaros_checksum.py): "Correct Check Sum: N" printed, or bad input ("Incorrect Check Sum:
    N != M", Ikaros's words); a model with a module of another family cannot be summed (a warning)."""
    from .graph.ikg import parse_xml
    from .ikaros_checksum import check_sum
    try:
        root = parse_xml(Path(file).read_text(encoding="utf-8"), str(file))
    except (OSError, GraphError):
        return
    line = root.attr_lines.get("check_sum", root.line)
    try:
        correct = int(str(expected).strip())
    except ValueError:
        raise GraphError(f'check_sum "{expected}": expected an integer', file, line) from None
    calculated = check_sum(rt, root.attrs.get("name", ""))
    if calculated is None:
        warnings.warn(f"{file}:{line}: check_sum not checked: a module's class is not one of Ikaros's "
                      "(its class file is unknown here)", RuntimeWarning, stacklevel=2)
    elif calculated == correct:
        print(f"Correct Check Sum: {calculated}", flush=True)
    else:
        raise GraphError(f"Incorrect Check Sum: {calculated} != {correct}", file, line)


def root_name(path) -> str:
    """The name of the .ikg's root group (Ikaros's paths start with it), "" if it has none."""
    from .graph.ikg import parse_xml
    try:
        return parse_xml(Path(path).read_text(encoding="utf-8"), str(path)).attrs.get("name", "")
    except (OSError, GraphError):
        return ""


def _ikaros_text(value) -> str:
    """A parameter value as Ikaros's ``operator<<`` writes it: ``[[1, 2], [3, 0]]``, ``0.5``, ``true``."""
    import numpy as np
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, np.ndarray) or isinstance(value, (list, tuple)):
        arr = np.asarray(value, dtype=object)
        if arr.ndim == 0:
            return _ikaros_text(arr.item())
        return "[" + ", ".join(_ikaros_text(v) for v in (list(value) if not isinstance(value, np.ndarray)
                                                          else list(value))) + "]"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


# What Ikaros's info lists for a group (Component base parameters) and, besides, for the root
# (its WebUI settings), with Ikaros's values (kernel_setup.cc AddGroup; "warning": an inherited log level).
GROUP_INFO = (("log_level", "warning"), ("module_start", "at_tick"), ("start_tick", "0"))
ROOT_INFO = (("color", "black"), ("gray_quality", "70"), ("rgb_quality", "75"), ("snapshot_interval", "0.1"),
             ("webui_log_buffer_limit", "500"), ("webui_req_int", "0.1"))


def parameter_listing(rt, root: str) -> str:
    """Ikaros's ``ListParameters``: every parameter of every module and group by full path, in
    name order; a module's ``ikaros_info()`` (the Ikaros family) gives its values as Ikaros shows them."""
    from .graph.group_port import GroupPort
    prefix = f"{root}." if root else ""
    rows = []
    for name, mod in rt.built.modules.items():
        if isinstance(mod, GroupPort):
            continue                         # a group's <input>/<output>: a buffer in Ikaros, no parameters
        shown = mod.ikaros_info() if hasattr(mod, "ikaros_info") else {}
        for pname in type(mod).parameters:
            text = shown[pname] if pname in shown else _ikaros_text(mod.__dict__.get(pname))
            rows.append(f"\t{prefix}{name}.{pname}: {text}")
    if root:
        groups = [(prefix + g, spec.params) for g, spec in rt.graph.groups.items()]
        for path, params, extra in [(root, rt.graph.params, ROOT_INFO)] + [(g, p, ()) for g, p in groups]:
            for pname, default in GROUP_INFO + extra:
                value = params.get(pname)
                rows.append(f"\t{path}.{pname}: {default if value is None else _ikaros_text(value)}")
    return "\nParameters:\n" + "\n".join(sorted(rows))


def _serve(rt, args, ticks, run, port, start, realtime) -> int:
    """Serve Ikaros's routes while the run goes on; after the run, stay up until /quit (batch: exit)."""
    from .view.ikaros_routes import IkarosBridge, ikaros_routes
    from .view.server import PageServer
    bridge = IkarosBridge(rt, paused=not start, realtime=realtime)
    host = args.options.get("B", "127.0.0.1")
    server = PageServer(bridge, host, port, args.options.get("a"), extra_routes=ikaros_routes(bridge))
    server.start()
    print(f"Ikaros routes at {server.url}", file=sys.stderr, flush=True)     # with the token, if one is needed
    try:
        rt.run(ticks, controller=bridge, **run)
        bridge.finish(rt.clock.stop_reason or bridge.stop_reason or "all ticks run")
        if not args.options.get("b"):
            while not bridge.quit_requested.wait(0.5):
                pass
        return EXIT_OK
    finally:
        if not bridge.finished:
            bridge.finish("failed")
        server.close()
