"""The ``ikaros-py`` command: a thin layer over the Python API.

Exit codes: 0 done; 1 a module raised during the run (recording kept up to the tick
before); 2 bad input (graph, parameter, plugin, file), one line ``file:line: message``;
130 / 143 stopped by SIGINT / SIGTERM (recording flushed).
"""
from __future__ import annotations

import argparse
import functools
import json
import os
import sys
import time
from pathlib import Path
import traceback
import warnings

from . import __version__
from .errors import GraphError, RunError, Stopped

EXIT_OK, EXIT_RUN, EXIT_INPUT = 0, 1, 2


def _overrides(items) -> dict:
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise GraphError(f"--set {item}: expected NAME.PARAM=VALUE", "--set")
        out[name.strip()] = value
    return out


def _load(args):
    from .builtins import resolve
    from .graph import load_graph
    graph = load_graph(resolve(args.graph, "graphs"), overrides=_overrides(getattr(args, "set", None)),
                       plugins=getattr(args, "plugin", None) or [])
    if getattr(args, "replay", None):
        from .graph.instance_replay import parse_replay, replay
        for item in args.replay:
            graph = replay(graph, *parse_replay(item))
    return graph


def cmd_run(args) -> int:
    from .runtime import Runtime
    if args.resume:
        return _cmd_resume(args)
    if args.graph is None:
        raise GraphError("run needs a GRAPH (or --resume RUN_DIR)", "run")
    _check_state_args(args)
    graph = _load(args)
    if args.record and args.replay:
        from .graph.instance_replay import parse_replay
        for item in args.replay:
            if Path(parse_replay(item)[1]).resolve() == Path(args.record).resolve():
                raise GraphError(f"--record {args.record} is the recording --replay {item} plays: "
                                 "record into another directory", "--record")
    signals = None
    if args.signals:
        signals = [s.strip() for s in args.signals.split(",") if s.strip()]
    if args.paused and not args.serve:
        raise GraphError("--paused only makes sense with --serve (start paused, play from the page)", "--paused")
    _check_run_options(args, graph)
    rt = Runtime(graph, seed=args.seed, **_executor(args.executor, args.ticks if args.ticks is not None
                                                     else graph.ticks))
    try:
        if args.load_state:
            rt.load_state(args.load_state, only=args.load_only or None)
        run = dict(record=args.record, signals=signals, progress=not args.quiet, realtime=args.realtime,
                   check_finite=args.check_finite, overwrite=args.overwrite)
        if args.checkpoint_every is not None:
            run.update(checkpoint_every=args.checkpoint_every, run_info=_run_info(args, graph, signals))
        if args.serve:
            from .view.serve_run import run_served
            ticks = run_served(rt, args.ticks, run, paused=args.paused, speed=args.speed, host=args.host,
                               port=args.port, token=args.token)
        else:
            ticks = rt.run(args.ticks, speed=args.speed, **run)
        if args.save_state:
            rt.save_state(args.save_state)
    except BaseException:
        rt.close(on_error="warn")       # the run's own error is the one to report
        raise
    rt.close()
    if not args.quiet:
        where = f"; recorded {len(rt.recorder.names)} signals to {args.record}" if rt.recorder else ""
        stop = f" ({rt.clock.stop_reason})" if rt.clock.stop_reason else ""
        late = f"; {rt.pacer.summary()}" if rt.pacer is not None and rt.pacer.late_ticks else ""
        print(f"ran {ticks} ticks{stop}{where}{late}", file=sys.stderr)
    return EXIT_OK


def _executor(name: str, ticks: int | None = None) -> dict:
    """Runtime's executor= for ``--executor``: auto (the Runtime's default: batched where a
    class's batch is faster in a run of ``ticks`` ticks, when known), or serial/batched forced."""
    from .batched import BatchedExecutor, choose_executor
    from .executor import SerialExecutor
    if name == "serial":
        return {"executor": SerialExecutor}
    if name == "batched":
        return {"executor": functools.partial(BatchedExecutor, ticks=ticks)}
    return {} if ticks is None else {"executor": functools.partial(choose_executor, ticks=ticks)}


def _check_run_options(args, graph) -> None:
    """Every pacing and page option checked before anything is built or created (a record
    directory, a socket): bad input leaves nothing behind."""
    from .pacing import check_pacing
    if args.serve or args.realtime or args.speed is not None:    # a served run starts in real time
        check_pacing(graph.tick_duration, 1.0 if args.speed is None else args.speed,
                     "--speed" if args.speed is not None else ("--realtime" if args.realtime else "--serve"))
    if args.serve:
        _check_page_options(args)


def _check_page_options(args) -> None:
    from .view.server import check_token
    if not 0 <= args.port <= 65535:
        raise GraphError(f"--port must be 0..65535 (0: any free port), got {args.port}", "--port")
    check_token(args.token, args.host)
def _check_state_args(args) -> None:
    """The state flags, checked before anything runs."""
    if args.load_only and not args.load_state:
        raise GraphError("--load-only picks instances of the state given with --load-state", "--load-only")
    if args.save_state:
        folder = Path(args.save_state).resolve().parent
        if not folder.is_dir():
            raise GraphError(f"--save-state {args.save_state}: the folder {folder} does not exist", "--save-state")
        if Path(args.save_state).is_dir():
            raise GraphError(f"--save-state {args.save_state} is a directory; name a file", "--save-state")


def _run_info(args, graph, signals) -> dict:
    """How this run was started, for ``run --resume`` (paths made absolute)."""
    import os

    def absolute(p):
        return os.path.abspath(p) if p and os.path.exists(p) else p
    from .builtins import resolve
    return {"graph": absolute(str(resolve(args.graph, "graphs"))), "set": _overrides(args.set), "plugin": [absolute(p) for p in args.plugin or []],
            "replay": args.replay or [], "seed": args.seed, "ticks": args.ticks if args.ticks is not None else graph.ticks,
            "signals": signals, "executor": args.executor, "checkpoint_every": args.checkpoint_every,
            "load_state": absolute(args.load_state), "load_only": args.load_only or []}


def _cmd_resume(args) -> int:
    """run --resume RUN_DIR: continue a stopped, interrupted or killed run from its last
    checkpoint, cutting its recording to that tick and appending to it."""
    from .graph import load_graph
    from .recording import is_recording, load_recording
    from .runtime import Runtime, checkpoints
    from .state import StateFileError
    run_dir = Path(args.resume)
    given = [flag for flag, value in (("GRAPH", args.graph), ("--set", args.set), ("--plugin", args.plugin),
                                      ("--replay", args.replay), ("--record", args.record),
                                      ("--load-state", args.load_state), ("--save-state", args.save_state),
                                      ("--ticks", args.ticks), ("--serve", args.serve)) if value]
    if given:
        raise GraphError(f"--resume takes the graph and its settings from the run's meta.json: drop {given[0]}",
                         "--resume")
    if not is_recording(run_dir):
        raise GraphError("--resume: not a recording", str(run_dir))
    old = load_recording(run_dir)
    info = old.meta.get("run")
    if not isinstance(info, dict) or not isinstance(info.get("graph"), str):
        raise GraphError("--resume: this recording was not made with --checkpoint-every (meta.json has no 'run')",
                         str(run_dir))
    if old.meta.get("status") == "complete":
        print(f"{run_dir}: the run is complete; nothing to resume", file=sys.stderr)
        return EXIT_OK
    graph = load_graph(info["graph"], overrides=info.get("set") or {}, plugins=info.get("plugin") or [])
    if info.get("replay"):
        from .graph.instance_replay import parse_replay, replay
        for item in info["replay"]:
            graph = replay(graph, *parse_replay(item))
    executor = _executor(info.get("executor", "auto"))
    start = int(old.meta.get("start_tick", 0))
    rt = Runtime(graph, seed=info.get("seed", 0), **executor)
    try:
        tick, used = start, None
        for tick_k, path in reversed(checkpoints(run_dir)):
            try:
                rt.load_state(path)
            except StateFileError as exc:           # a damaged newest one: the one before it
                warnings.warn(f"{path}: skipped: {exc.message}", RuntimeWarning, stacklevel=1)
                continue
            tick, used = tick_k, path
            break
        if used is None:                            # killed before its first checkpoint: from the start
            rt.close()
            rt = Runtime(graph, seed=info.get("seed", 0), **executor)
            if info.get("load_state"):
                rt.load_state(info["load_state"], only=info.get("load_only") or None)
        total = info.get("ticks")
        remaining = None if total is None else start + total - tick
        if not args.quiet:
            print(f"resuming {run_dir} at tick {tick}" + (f" from {used.name}" if used else " (no checkpoint yet: "
                  "from the start)"), file=sys.stderr)
        ticks = 0
        if remaining is None or remaining > 0:
            ticks = rt.run(remaining, record=run_dir, signals=info.get("signals") or None, progress=not args.quiet,
                           checkpoint_every=info.get("checkpoint_every"), append_at=tick - start, run_info=info)
    except BaseException:
        rt.close(on_error="warn")
        raise
    rt.close()
    if not args.quiet:
        print(f"ran {ticks} more ticks; the recording in {run_dir} holds {load_recording(run_dir).ticks}",
              file=sys.stderr)
    return EXIT_OK


def cmd_view(args) -> int:
    from .view.recording_view import ReplaySource
    from .view.server import PageServer
    _check_page_options(args)
    source = ReplaySource(args.run)
    server = PageServer(source, args.host, args.port, args.token)
    server.start()
    print(f"replay page: {server.url}", flush=True)
    try:
        while not source.stop_requested.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
    return EXIT_OK


def cmd_validate(args) -> int:
    from .runtime import Runtime
    graph = _load(args)
    rt = Runtime(graph, seed=0)          # builds and calls every init: modules check their parameters there
    rt.close()
    net = rt.built
    print(f"{graph.path}: {len(graph.instances)} modules, {len(graph.connections)} connections, "
          f"tick_duration {graph.tick_duration} s, ticks {graph.ticks}")
    print("schedule (tick order):")
    for i, (name, mod) in enumerate(net.modules.items()):
        outs = ", ".join(f"{o}{tuple(net.outputs[f'{name}.{o}'].shape)}" for o in type(mod).outputs)
        print(f"  {i:3d}  {name} ({type(mod).__name__})" + (f" -> {outs}" if outs else ""))
    delayed = [c for c in graph.connections if c.delay]
    if delayed:
        print("delayed connections:")
        for c in delayed:
            print(f"  {c.source_port} -> {c.target_port} (delay {c.delay})")
    return EXIT_OK


def cmd_modules(args) -> int:
    from .plugins import Registry
    reg = Registry()
    for spec in args.plugin or []:
        reg.add_plugin(spec, file="--plugin")
    for name in reg.names():
        try:
            doc = (reg.get(name).__doc__ or "").strip().splitlines()
        except GraphError as exc:
            doc = [f"(cannot load: {exc.message})"]
        print(f"{name:20s} {doc[0] if doc else ''}  [{reg.origin(name)}]")
    return EXIT_OK


def cmd_describe(args) -> int:
    from .class_docs import describe_class, describe_markdown
    from .plugins import Registry
    reg = Registry()
    for spec in args.plugin or []:
        reg.add_plugin(spec, file="--plugin")
    if args.cls is None and not args.all:
        raise GraphError("name a CLASS (see 'ikaros-py modules') or give --all", "describe")
    names = reg.names() if args.all else [args.cls]
    if not args.all and Path(args.cls).suffix.lower() in (".ikg", ".yaml", ".yml") and Path(args.cls).is_file():
        # a graph file (YAML or Ikaros .ikg): describe the classes it uses, in graph order
        from .graph import load_graph
        graph = load_graph(args.cls, plugins=args.plugin or [])
        classes = list(dict.fromkeys(i.cls for i in graph.instances.values()))
        print("\n\n".join(describe_class(c) for c in classes))
        return EXIT_OK
    if args.markdown:
        parts = ["# Module reference", "", "Generated by `ikaros-py describe --all --markdown`; each class "
                 "states its frames and units in its description and its port and parameter docs.", ""]
        parts += [describe_markdown(reg.get(n, file="describe"), reg.origin(n)) for n in names]
        print("\n".join(parts))
    else:
        print("\n\n".join(describe_class(reg.get(n, file="describe")) for n in names))
    return EXIT_OK


def cmd_check(args) -> int:
    from .checker import check_plugin
    bad = 0
    for report in check_plugin(args.plugin_spec, ticks=args.ticks):
        if report.problems:
            bad += 1
            print(f"{report.name}: {len(report.problems)} problem(s)")
        else:
            ran = f"built and ticked {report.ticked} times with its defaults" if report.ticked else "static checks pass"
            state = "; state: save -> load -> tick as uninterrupted" if report.state_checked else ""
            if report.batch_checked:
                state += f"; batch_tick: as tick on {report.batch_checked} instances"
            print(f"{report.name}: ok ({ran}){state}")
        for p in report.problems:
            print(f"  problem: {p}")
        for n in report.notes:
            print(f"  note: {n}")
    return EXIT_INPUT if bad else EXIT_OK


def cmd_graph(args) -> int:
    from .drawing import write_drawing
    graph = _load(args)
    write_drawing(graph, args.output)
    print(f"wrote {args.output}", file=sys.stderr)
    return EXIT_OK


def cmd_schema(args) -> int:
    from .graph.schema import graph_schema
    from .plugins import Registry
    print(json.dumps(graph_schema(Registry().names()), indent=2))
    return EXIT_OK


def cmd_plot(args) -> int:
    if args.figure == "signals":          # the kernel's own generic plot (ikaros_py/signal_plot.py)
        return _plot_signals(args)
    if args.signals or args.t_from is not None or args.t_to is not None:
        raise GraphError("--signals, --from and --to go with 'plot signals'", "plot")
    from .figures import load_figure
    from .recording import load_recording
    draw = load_figure(args.figure, "plot")
    from .sweep import is_sweep, load_sweep
    rec = load_sweep(args.run) if is_sweep(args.run) else load_recording(args.run)
    default_out = f"{args.figure.rpartition(':')[2]}.png"
    options = {}
    if args.tick is not None:
        import inspect
        if "tick" not in inspect.signature(draw).parameters:
            raise GraphError(f"--tick: figure '{args.figure}' draws no single moment (fig5 does)", "--tick")
        options["tick"] = args.tick
    return _draw(draw, args.figure, rec, args.output or default_out, str(args.run), **options)


def _plot_signals(args) -> int:
    from .recording import load_recording
    from .signal_plot import plot_signals
    if not args.signals:
        raise GraphError("plot signals needs --signals 'a.b,c.*' (glob patterns over the recorded names)",
                         "--signals")
    rec = load_recording(args.run)
    patterns = [s.strip() for s in args.signals.split(",") if s.strip()]
    out = args.output or "signals.png"
    drawn = plot_signals(rec, patterns, out, t_from=args.t_from, t_to=args.t_to, where=str(args.run))
    print(f"wrote {out} ({len(drawn)} signals)", file=sys.stderr)
    return EXIT_OK


def _figure_list() -> str:
    """The registered figures with the first line of their docstrings (for ``plot --help``)."""
    from .figures import figure_catalog, load_figure
    lines = ["", "figures (entry-point group ikaros_py.figures):"]
    for name in sorted(figure_catalog()):
        try:
            doc = (load_figure(name).__doc__ or "").strip().splitlines()
        except GraphError as exc:
            doc = [f"(cannot load: {exc.message})"]
        lines.append(f"  {name:10s} {doc[0] if doc else ''}")
    return "\n".join(lines) + "\n"


def _draw(draw, figure, rec, out, where, **options) -> int:
    from .figures import summary_lines
    from .recording import jsonable
    try:
        result = draw(rec, out, **options)
    except (KeyError, ValueError) as exc:
        raise GraphError(f"cannot draw {figure} from this recording: {exc.args[0] if exc.args else exc}",
                         where) from None
    numbers = Path(out).with_suffix(".json")          # beside the image: DIR.d/fig -> DIR.d/fig.json
    with open(numbers, "w") as fh:
        fh.write(json.dumps(jsonable(result), indent=1) + "\n")
    print("\n".join(summary_lines(jsonable(result))))
    print(f"wrote {out}; the numbers behind it in {numbers}", file=sys.stderr)
    return EXIT_OK


def cmd_sweep(args) -> int:
    from .figures import figure_catalog, known_figure, load_figure
    from .builtins import resolve
    from .sweep import load_spec, load_sweep, run_sweep
    spec_file = resolve(args.spec, "experiments")          # a path wins; else a built-in spec by name
    spec = load_spec(spec_file, overrides=_overrides(args.set))
    figures = figure_catalog()
    if args.plot and not (spec["figure"] and known_figure(spec["figure"], figures)):
        raise GraphError(f"the spec names no known 'figure' to draw (known: {', '.join(sorted(figures))})",
                         spec_file)
    out = args.out or str(Path("runs") / Path(args.spec).stem)
    index = run_sweep(spec, out, workers=args.workers, ticks=args.ticks, progress=not args.quiet,
                      overwrite=args.overwrite, resume=args.resume, record=not args.no_recordings,
                      executor=args.executor, address=args.address, checkpoint_every=args.checkpoint_every)
    runs = index["runs"]
    failed = {n: r.get("error", r["status"]) for n, r in runs.items() if r["status"] != "complete"}
    for name, error in failed.items():
        print(f"error: run '{name}': {error}", file=sys.stderr)
    if not args.quiet:
        print(f"ran {len(runs) - len(failed)} of {len(runs)} runs ({len(spec['variants'])} variants x "
              f"{len(spec['seeds'])} seeds) into {out}; table {Path(out) / 'results.csv'}", file=sys.stderr)
    if args.plot and len(failed) < len(runs):
        code = _draw(load_figure(spec["figure"], spec_file), spec["figure"], load_sweep(out), args.plot, out)
        return EXIT_RUN if failed else code
    return EXIT_RUN if failed else EXIT_OK


def cmd_graphs(args) -> int:
    from .builtins import listing
    print(listing(), end="")
    return EXIT_OK


def cmd_copy(args) -> int:
    from .builtins import copy
    written = copy(args.name, args.dir)
    for path in written:
        print(path)
    print(f"copied {args.name} with {len(written) - 1} file(s) it uses into {args.dir}; "
          f"run it from anywhere: ikaros-py {'sweep' if 'graph' in _spec_keys(written[0]) else 'run'} "
          f"{written[0]}", file=sys.stderr)
    return EXIT_OK


def _spec_keys(path) -> set:
    """Top-level keys of a copied file that says whether it is a sweep spec (``graph:``) or a graph."""
    import yaml
    doc = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    return set(doc) if isinstance(doc, dict) else set()


def make_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ikaros-py", description="Run Ikaros-style dataflow module graphs.")
    p.add_argument("--version", action="version", version=f"ikaros-py {__version__}")
    p.add_argument("--debug", action="store_true", help="show full tracebacks")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    def graph_args(sp, with_set=True, optional=False):
        sp.add_argument("graph", help="the YAML graph file, or the name of a built-in graph "
                                      "(`ikaros-py graphs` lists them; a path wins over a name)",
                        **({"nargs": "?"} if optional else {}))
        if with_set:
            sp.add_argument("--set", action="append", metavar="NAME.PARAM=VALUE",
                            help="override a module or group parameter, a graph parameter, or the "
                                 "graph's tick_duration or ticks (repeatable)")
        sp.add_argument("--plugin", action="append", metavar="FILE|MODULE",
                        help="load module classes from a file or importable module (repeatable)")

    def page_args(sp):
        sp.add_argument("--port", type=int, default=8765, help="port of the page (default 8765; 0: any free one)")
        sp.add_argument("--host", default="127.0.0.1",
                        help="address to listen on (default 127.0.0.1; any other needs a token)")
        sp.add_argument("--token", help="require this token (default: generated and printed for a non-loopback "
                                        "--host)")

    r = sub.add_parser("run", help="run a graph", description="Run a graph (batch mode: as fast as possible).")
    graph_args(r, optional=True)
    r.add_argument("--ticks", type=int, help="number of ticks (default: the graph's 'ticks')")
    r.add_argument("--seed", type=int, default=0, help="run seed (default 0): same seed, same run")
    r.add_argument("--executor", choices=["auto", "serial", "batched"], default="auto",
                   help="auto (default): batched where a class has enough instances for its batched tick to be "
                        "faster (e.g. 24+ scouts), else serial; serial: one module after another (the "
                        "reference); batched: instances of a class that offers a batched tick run as one call "
                        "(the same results bit for bit either way)")
    r.add_argument("--record", metavar="DIR", help="stream recorded outputs to DIR")
    r.add_argument("--signals", metavar="PATTERN,...", help="record these output patterns instead of 'record:'")
    replay_help = ("play INSTANCE's connected outputs from the recording in RUN_DIR instead of running it "
                   "(repeatable); the run ends with the recording")
    r.add_argument("--replay", action="append", metavar="INSTANCE=RUN_DIR", help=replay_help)
    r.add_argument("--overwrite", action="store_true",
                   help="allow --record into a directory that holds other files (they are kept: only "
                        "the recorder's own files are ever deleted)")
    r.add_argument("--realtime", action="store_true",
                   help="keep ticks on the wall clock at tick_duration; falling behind is reported "
                        "(stderr, progress line, meta.json)")
    r.add_argument("--speed", type=float, metavar="X",
                   help="run at X times real time (implies --realtime; 0.5 = half speed)")
    r.add_argument("--check-finite", action="store_true", help="stop at the first NaN/Inf in any output")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    st = r.add_argument_group("state and checkpoints")
    st.add_argument("--save-state", metavar="PATH", help="after the last tick, write the run's state to PATH "
                    "(one .npz of arrays and JSON)")
    st.add_argument("--load-state", metavar="PATH", help="start from the state in PATH (saved by --save-state or a "
                    "checkpoint): the clock continues from its tick, so a recording starts there")
    st.add_argument("--load-only", action="append", metavar="PATTERN",
                    help="with --load-state: load only the instances matching this glob (repeatable); the others "
                         "and the clock start fresh, e.g. '*.attentive_tracker' keeps what the scouts learned")
    st.add_argument("--checkpoint-every", type=int, metavar="N",
                    help="every N ticks write a checkpoint into the --record directory (atomically; the last two "
                         "kept), for --resume")
    st.add_argument("--resume", metavar="RUN_DIR",
                    help="continue the stopped, interrupted or killed run recorded in RUN_DIR (made with "
                         "--checkpoint-every) from its last checkpoint, appending to its recording (no GRAPH)")
    served = r.add_argument_group("live page (needs the 'view' extra)")
    served.add_argument("--serve", action="store_true",
                        help="serve the live page and its API while running (real time; the page can switch "
                             "to as fast as possible); after the last tick it stays up until Stop or Ctrl-C")
    page_args(served)
    served.add_argument("--paused", action="store_true", help="with --serve: start paused (play from the page)")
    r.set_defaults(func=cmd_run)

    v = sub.add_parser("validate", help="load a graph, resolve shapes and print the schedule")
    graph_args(v)
    v.add_argument("--replay", action="append", metavar="INSTANCE=RUN_DIR", help=replay_help)
    v.set_defaults(func=cmd_validate)

    m = sub.add_parser("modules", help="list the module classes found")
    m.add_argument("--plugin", action="append", metavar="FILE|MODULE", help="also load these plugins")
    m.set_defaults(func=cmd_modules)

    d = sub.add_parser("describe", help="ports and parameters of a module class")
    d.add_argument("cls", metavar="CLASS", nargs="?")
    d.add_argument("--all", action="store_true", help="every class found")
    d.add_argument("--markdown", action="store_true", help="Markdown tables (docs/modules.md)")
    d.add_argument("--plugin", action="append", metavar="FILE|MODULE", help="also load these plugins")
    d.set_defaults(func=cmd_describe)

    c = sub.add_parser("check", help="check the module classes of a plugin file or module",
                       description="Static checks of every Module subclass a plugin defines, then a smoke "
                                   "run with default parameters and zero inputs. Exit 2 if any problem.")
    c.add_argument("plugin_spec", metavar="FILE|MODULE")
    c.add_argument("--ticks", type=int, default=3, help="ticks of the smoke run (default 3)")
    c.set_defaults(func=cmd_check)

    g = sub.add_parser("graph", help="draw a graph's wiring (.dot, .mmd, .png)")
    graph_args(g)
    g.add_argument("-o", "--output", required=True, help="output file: .dot, .mmd, .png, .svg")
    g.set_defaults(func=cmd_graph)

    pl = sub.add_parser("plot", help="draw a figure from a recording, print its numbers",
                        description="Draw a figure from a recording or sweep directory; the numbers behind "
                                    "it are printed and written next to the image as JSON.")
    pl.add_argument("figure", help="which figure: a name registered in the entry-point group "
                    "ikaros_py.figures (the paper's figures are), or package.module:function, or file.py:function; "
                    "or 'signals' (with --signals): any recorded signals against time")
    pl.add_argument("run", metavar="RUN_DIR", help="a recording directory (--record) or a sweep directory")
    pl.add_argument("--tick", type=int, metavar="N", help="the moment to draw, for figures of one moment (fig5)")
    pl.add_argument("-o", "--output", help="image file (default FIGURE.png); numbers go to the same name .json")
    pl.add_argument("--signals", metavar="PATTERN,...",
                    help="plot signals: which recorded outputs (glob patterns, e.g. 'a.b,c.*')")
    pl.add_argument("--from", dest="t_from", type=float, metavar="T", help="plot signals: start time, seconds")
    pl.add_argument("--to", dest="t_to", type=float, metavar="T", help="plot signals: end time, seconds")
    pl.set_defaults(func=cmd_plot)
    plain_help = pl.format_help
    pl.format_help = lambda: plain_help() + _figure_list()     # only when asked: it imports the figures

    vw = sub.add_parser("view", help="replay a recording (or a sweep's) in the live page",
                        description="Serve the live page over a finished, growing or cut-short recording, "
                                    "with a timeline to scrub and play back at any speed; a directory of "
                                    "recordings (a sweep) lists its variants. Stop from the page or Ctrl-C ends it.")
    vw.add_argument("run", metavar="RUN_DIR", help="a recording directory, or a sweep directory")
    page_args(vw)
    vw.set_defaults(func=cmd_view)

    sw = sub.add_parser("sweep", help="run a graph under several sets of overrides (a sweep spec)",
                        description="Run every variant x seed of a sweep spec into OUT/<variant>/seed<k>/ (in "
                                    "parallel), write OUT/results.csv as runs finish and OUT/sweep.json (the "
                                    "index), then optionally draw the spec's figure. Exit 1 if a run failed, "
                                    "130/143 on SIGINT/SIGTERM (finished runs are kept: --resume goes on).")
    sw.add_argument("spec", help="the sweep spec (YAML), e.g. experiments/fig7.yaml, or the name of a built-in "
                                 "one (fig7; `ikaros-py graphs` lists them; a path wins over a name)")
    sw.add_argument("--set", action="append", metavar="KEY=VALUE",
                    help="override a key of the spec (seeds=2, ticks=920, figure=fig6), checked as in the "
                         "file (repeatable)")
    sw.add_argument("--out", help="sweep directory (default runs/<spec name>)")
    sw.add_argument("--workers", type=int, default=2, help="runs at once (default 2): worker processes")
    sw.add_argument("--ticks", type=int, help="override the spec's ticks (e.g. a quick look)")
    sw.add_argument("--plot", metavar="OUT.png", help="draw the spec's figure into this file when done")
    sw.add_argument("--overwrite", action="store_true", help="allow a non-sweep directory as --out")
    sw.add_argument("--resume", action="store_true",
                    help="skip the runs already complete in --out (the same spec; a changed one is refused)")
    sw.add_argument("--no-recordings", action="store_true",
                    help="keep no recordings, only results.csv (figures that need traces cannot be drawn)")
    sw.add_argument("--executor", choices=("local", "dask"), default="local",
                    help="local: worker processes on this machine (default); dask: a Dask cluster "
                         "(needs the 'dask' extra)")
    sw.add_argument("--address", metavar="tcp://HOST:PORT",
                    help="the scheduler of an existing Dask cluster (default: a LocalCluster of --workers)")
    sw.add_argument("--checkpoint-every", type=int, metavar="N",
                    help="each run writes a checkpoint into its recording every N ticks, so that --resume "
                         "continues an interrupted run from there instead of from its start")
    sw.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    sw.set_defaults(func=cmd_sweep)

    gs = sub.add_parser("graphs", help="list the built-in graphs and experiment specs, one line each",
                        description="The graphs and sweep specs installed with the package: run, validate, "
                                    "sweep or copy them by name.")
    gs.set_defaults(func=cmd_graphs)

    cp = sub.add_parser("copy", help="copy a built-in graph or spec, with the files it uses, into a folder",
                        description="Write an editable, self-contained copy of a built-in graph or sweep spec "
                                    "(or of any graph file): the file, its group files and plugins, references "
                                    "rewritten, so that it runs from any folder. Nothing is overwritten.")
    cp.add_argument("name", metavar="NAME", help="a built-in graph or experiment (`ikaros-py graphs`), or a file")
    cp.add_argument("dir", metavar="DIR", help="the folder to write into (created if needed)")
    cp.set_defaults(func=cmd_copy)

    s = sub.add_parser("schema", help="print the JSON Schema of graph files")
    s.set_defaults(func=cmd_schema)
    return p


def _warn(message, category, filename, lineno, file=None, line=None):
    print(f"warning: {message}", file=sys.stderr)


THREAD_WAIT = 2.0      # seconds the command waits at its end for threads a plugin left running


def main(argv=None) -> int:
    """Run one command; returns its exit code.  Threads a plugin started and left running
    (not daemon threads) do not keep the process alive: after THREAD_WAIT seconds they are
    warned about and, on the command line (``argv`` None), the process exits without them
    (output flushed first)."""
    import threading
    before = set(threading.enumerate())
    code = _main(argv)
    deadline = time.monotonic() + THREAD_WAIT
    stray = [t for t in threading.enumerate() if t not in before and not t.daemon and t.is_alive()]
    for thread in stray:
        thread.join(max(0.0, deadline - time.monotonic()))
    stray = [t for t in stray if t.is_alive()]
    if stray:
        names = ", ".join(repr(t.name) for t in stray[:5])
        print(f"warning: {len(stray)} thread(s) started by a plugin still running after the command ended "
              f"({names}); exiting without waiting for them (make them daemon threads, or end them in "
              "close())", file=sys.stderr)
        if argv is None:
            for stream in (sys.stdout, sys.stderr):
                try:
                    stream.flush()
                except (OSError, ValueError):
                    pass
            os._exit(code)
    return code


def _main(argv=None) -> int:
    from .ikaros_cli import looks_like_ikaros
    if looks_like_ikaros(sys.argv[1:] if argv is None else argv):   # Ikaros's own command line (ikaros_cli.py)
        from .ikaros_cli import main as ikaros_main
        return ikaros_main(sys.argv[1:] if argv is None else argv)
    parser = make_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return EXIT_INPUT
    warnings.showwarning = _warn
    try:
        return args.func(args)
    except GraphError as exc:
        if args.debug:
            traceback.print_exc()
        print(str(exc), file=sys.stderr)
        return EXIT_INPUT
    except RunError as exc:
        if args.debug:
            traceback.print_exception(exc.__cause__ or exc)
        print(f"error: {exc}", file=sys.stderr)
        _say_recording(args)
        return EXIT_RUN
    except Stopped as exc:
        print(f"{exc}", file=sys.stderr)
        _say_recording(args)
        return exc.exit_code
    except KeyboardInterrupt:
        print("stopped by SIGINT", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (`ikaros-py modules | head`): not our error; silence the
        # interpreter's flush of the dead pipe at exit
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


def _say_recording(args):
    if getattr(args, "record", None):
        from .recording import is_recording, load_recording
        if is_recording(args.record):
            try:
                n = load_recording(args.record).ticks
                held = f"ticks 0..{n - 1}" if n else "no ticks (the run failed in its first tick)"
                print(f"recording in {args.record} holds {held} (marked incomplete)", file=sys.stderr)
            except GraphError:
                pass


if __name__ == "__main__":
    sys.exit(main())
