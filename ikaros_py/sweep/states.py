"""A sweep's learned state: ``save_state`` (each run keeps its final state) and ``load_state``
(each run starts from one), both plain data in the spec.

``save_state: true``: each run, after its last tick, writes its state into its recording as
``state-TICK.npz`` (``Runtime.run(final_state="state")``, a recorder file: a re-run's overwrite
removes it with the rest).  It needs the recordings (refused under ``--no-recordings``).

``load_state: {file: TEMPLATE, only: [GLOB, ...]}``: before its first tick each run loads the
state TEMPLATE names (``Runtime.load_state(path, only=...)``).  TEMPLATE may hold ``{seed}``
(the run's seed), ``{index}`` (the seed's position in the spec's seed list, 0-based) and
``{variant}``; ``{{``/``}}`` are literal braces.  A relative path is relative to the spec
file's directory.  It names a state file (.npz) or a recording directory: then its newest
``state-*.npz``, else its newest checkpoint.  Every run's file must exist before any run
starts (``state_files``); a file that fails to load is that run's failure.

``check_state_keys`` checks the two keys (a spec file's lines, or a spec dict built in code);
``state_files`` finds each run's file (``newest_state``: the one a recording directory stands for);
``state_hashes`` the files' contents for the fingerprint.
"""
from __future__ import annotations

import hashlib
import string
from pathlib import Path

from ..errors import GraphError, did_you_mean, shown
from ..graph.yaml_lines import line_of

STATE_PREFIX = "state"                     # OUT/<variant>/seed<k>/state-TICK.npz
PLACEHOLDERS = ("seed", "index", "variant")
LOAD_KEYS = ("file", "only")


def state_key_lines(doc) -> dict:
    """The lines of ``save_state``, ``load_state`` and its entries in a spec file (a YAML
    mapping with lines); an entry given by ``--set`` (a negative line) is named by its key."""
    lines = {}
    for key in ("save_state", "load_state"):
        if key in doc:
            lines[key] = line_of(doc, key)
    given = doc.get("load_state")
    if isinstance(given, dict):
        for key in LOAD_KEYS:
            if key in given:
                top = lines["load_state"]
                lines[f"load_state.{key}"] = top if top < 0 else line_of(given, key, top)
    return lines


def located(message, file, lines: dict, key: str) -> GraphError:
    """An error at the line ``key`` (or the key above it) was written at; a key given by
    ``sweep --set`` (a negative line, once the spec is loaded) is named as ``--set KEY``."""
    line = lines.get(key, lines.get(key.partition(".")[0]))
    if line is not None and line < 0:
        return GraphError(message, f"--set {key.partition('.')[0]}")
    return GraphError(message, file, line)


def check_state_keys(spec: dict, file, lines: dict | None = None) -> dict:
    """``save_state`` (bool) and ``load_state`` ({file, only} or None) of ``spec``, checked;
    returns them normalised.  ``lines``: where each was written (state_key_lines)."""
    lines = lines or {}

    def bad(message, key):          # a negative line (a --set key): load_spec names the override
        return GraphError(message, file, lines.get(key, lines.get(key.partition(".")[0])))

    save = spec.get("save_state")
    if save is None:
        save = False
    if not isinstance(save, bool):
        raise bad(f"'save_state' must be true or false, got {shown(save)}", "save_state")
    load = spec.get("load_state")
    if load is None:
        return {"save_state": save, "load_state": None}
    if not isinstance(load, dict):
        raise bad(f"'load_state' must be a mapping {{file: TEMPLATE, only: [GLOB, ...]}}, got {shown(load)}",
                  "load_state")
    for key in load:
        if key not in LOAD_KEYS:
            raise bad(f"load_state: unknown key {shown(key)}{did_you_mean(str(key), LOAD_KEYS)} "
                      f"(keys: {', '.join(LOAD_KEYS)})", "load_state")
    template = load.get("file")
    if not isinstance(template, str) or not template.strip():
        raise bad(f"load_state: 'file' must be a path (a state file or a recording directory; {{seed}}, "
                  f"{{index}} and {{variant}} are filled in per run), got {shown(template)}", "load_state.file")
    _check_template(template, bad)
    only = load.get("only")
    if only is not None and not (isinstance(only, list) and only
                                 and all(isinstance(p, str) and p for p in only)):
        raise bad(f"load_state: 'only' must be a non-empty list of instance-name globs, got {shown(only)}",
                  "load_state.only")
    return {"save_state": save, "load_state": {"file": template, "only": None if only is None else list(only)}}


def _check_template(template: str, bad) -> None:
    try:
        fields = [(name, spec, conv) for _, name, spec, conv in string.Formatter().parse(template)
                  if name is not None]
    except ValueError as exc:                 # a lone { or }
        raise bad(f"load_state: 'file' {shown(template)}: {exc} (write {{{{ and }}}} for literal braces)",
                  "load_state.file") from None
    for name, spec, conv in fields:
        if name not in PLACEHOLDERS or spec or conv:
            shown_field = "{" + name + (f"!{conv}" if conv else "") + (f":{spec}" if spec else "") + "}"
            raise bad(f"load_state: 'file' {shown(template)} has the placeholder {shown_field}; known: "
                      "{seed}, {index}, {variant}", "load_state.file")


def _fill(template: str, spec: dict, run) -> Path:
    path = Path(template.format(seed=run.seed, index=spec["seeds"].index(run.seed), variant=run.variant))
    return path if path.is_absolute() else Path(spec["spec"]).parent / path


def newest_state(folder) -> Path | None:
    """A recording directory's newest ``state-*.npz``, else its newest checkpoint (None: neither)."""
    from ..runtime import checkpoints
    folder, states = Path(folder), []
    for p in folder.glob(f"{STATE_PREFIX}-*.npz"):
        tick = p.stem.partition("-")[2]
        if tick.isdigit() and p.is_file():
            states.append((int(tick), p))
    found = sorted(states) or [c for c in checkpoints(folder) if c[1].is_file()]
    return found[-1][1].resolve() if found else None


def state_files(spec: dict, lines: dict | None = None) -> dict:
    """Run id -> the state file it starts from (``load_state``; {} without it).  A missing one
    is a GraphError at the spec's ``load_state`` line naming the run and the path."""
    from .spec import runs_of            # spec.py imports this file
    load = spec.get("load_state")
    if not load:
        return {}
    lines = lines if lines is not None else spec.get("key_lines", {})
    files, missing = {}, []
    for run in runs_of(spec):
        path = _fill(load["file"], spec, run)
        found = newest_state(path) if path.is_dir() else path.resolve() if path.is_file() else None
        if found is None:
            missing.append((run, path))
        else:
            files[run.id] = found
    if missing:
        run, path = missing[0]
        what = "holds no state-*.npz and no checkpoint" if path.is_dir() else "does not exist"
        more = f" (and {len(missing) - 1} more runs' states)" if len(missing) > 1 else ""
        raise located(f"load_state: run '{run.id}': {path} {what}{more}", spec["spec"], lines, "load_state.file")
    return files


def state_hashes(files: dict) -> dict:
    """Run id -> the sha256 of its state file's content (a sweep resumed with other states is
    another experiment)."""
    digests, out = {}, {}
    for run_id, path in files.items():
        if path not in digests:
            h = hashlib.sha256()
            with open(path, "rb") as fh:
                for block in iter(lambda: fh.read(1 << 20), b""):
                    h.update(block)
            digests[path] = h.hexdigest()
        out[run_id] = digests[path]
    return out
