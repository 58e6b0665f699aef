"""Built-in graphs and experiment specs, found by name.

The shipped graphs (``graphs/*.yaml``, their group files and plugins) and sweep specs
(``experiments/*.yaml``) are data installed with the package: in a wheel they sit in
``ikaros_py/graphs/`` and ``ikaros_py/experiments/`` (``pyproject.toml`` maps the
checkout's top-level folders there), so a spec's ``graph: ../graphs/X.yaml`` holds in
both layouts; in a checkout (editable install) they are the top-level folders themselves.

``resolve(arg, kind)`` turns a command-line argument into a file: a path that exists
always wins; else a bare name (``multi_agent``, ``fig6.yaml``) or the checkout form
(``graphs/multi_agent.yaml``) names a built-in; else the error lists the names there are.
``search_dirs()`` is where a group file or plugin not found beside the graph naming it is
looked for: the folders of ``IKAROS_PY_PATH`` (os.pathsep-separated), then the built-in graphs.
``copy(name, dest)`` writes a self-contained, editable copy.
"""
from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

from .errors import GraphError, did_you_mean

KINDS = ("graphs", "experiments")
PATH_VARIABLE = "IKAROS_PY_PATH"


def builtin_dir(kind: str) -> Path | None:
    """The folder of built-in ``graphs`` or ``experiments``, or None if neither layout has it."""
    here = Path(__file__).resolve().parent
    if (here / kind).is_dir():                         # installed from a wheel
        return here / kind
    root = here.parent                                 # a checkout: the folders beside the kernel
    if (root / kind).is_dir() and (root / "pyproject.toml").is_file():
        return root / kind
    return None


def names(kind: str) -> dict[str, Path]:
    """Built-in name -> file, sorted by name."""
    folder = builtin_dir(kind)
    if folder is None:
        return {}
    return {p.stem: p for p in sorted(folder.glob("*.yaml"))}


def resolve(arg: str, kind: str) -> str:
    """The file ``arg`` names: an existing path, else a built-in of ``kind`` (see the module doc)."""
    if Path(arg).exists():
        return arg
    found = _builtin_named(arg, kind)
    if found is not None:
        return str(found)
    if _looks_like_name(arg):
        known = names(kind)
        word = kind[:-1]
        listed = ", ".join(known) or "none installed"
        raise GraphError(f"no file '{arg}' and no built-in {word} of that name{did_you_mean(_stem(arg), known)} "
                         f"(built-in {kind}: {listed}; `ikaros-py graphs` describes them)", arg)
    return arg                                         # a path that does not exist: the loader says so


def resolve_any(arg: str) -> str:
    """A path, else a built-in graph, else a built-in experiment spec (their names differ)."""
    if Path(arg).exists():
        return arg
    for kind in KINDS:
        found = _builtin_named(arg, kind)
        if found is not None:
            return str(found)
    known = [n for kind in KINDS for n in names(kind)]
    raise GraphError(f"no file '{arg}' and no built-in graph or experiment of that name"
                     f"{did_you_mean(_stem(arg), known)} (built-in: {', '.join(known) or 'none installed'})", arg)


def _stem(arg: str) -> str:
    return arg[:-5] if arg.endswith(".yaml") else arg


def _looks_like_name(arg: str) -> bool:
    return "/" not in arg and os.sep not in arg and re.fullmatch(r"[A-Za-z0-9_.-]+", arg) is not None


def _builtin_named(arg: str, kind: str) -> Path | None:
    """A bare name (``fig6``, ``fig6.yaml``) or ``graphs/NAME.yaml`` as written in the checkout."""
    parts = Path(arg).parts
    if len(parts) == 2 and parts[0] == kind and parts[1].endswith(".yaml"):
        arg = parts[1]
    elif not _looks_like_name(arg):
        return None
    return names(kind).get(_stem(arg))


def search_dirs() -> list[tuple[str, Path]]:
    """(label, folder) where a group file or plugin missing beside its graph is looked for."""
    dirs = [(PATH_VARIABLE, Path(d)) for d in os.environ.get(PATH_VARIABLE, "").split(os.pathsep) if d]
    graphs = builtin_dir("graphs")
    if graphs is not None:
        dirs.append(("built-in graphs", graphs))
    return dirs


def find_beside_or_builtin(ref: str, beside: Path) -> tuple[Path | None, str]:
    """``beside / ref`` if it is a file, else the first of ``search_dirs()`` holding ``ref``.

    Returns (path or None, where it looked: for the error message)."""
    first = beside / ref
    if first.is_file():
        return first, ""
    looked = [str(beside)]
    if not Path(ref).is_absolute():
        for label, folder in search_dirs():
            candidate = folder / ref
            if candidate.is_file():
                return candidate, ""
            looked.append(f"{folder} ({label})")
    return None, "looked in " + ", ".join(looked)


def description(path: Path) -> str:
    """One line: the file's ``description:``, else its first comment line."""
    import yaml
    try:
        text = path.read_text(encoding="utf-8")
        doc = yaml.safe_load(text)
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return "(unreadable)"
    if isinstance(doc, dict) and isinstance(doc.get("description"), str):
        return doc["description"].strip().splitlines()[0] if doc["description"].strip() else ""
    for line in text.splitlines():
        if line.startswith("#"):
            return line.lstrip("#").strip()
    return ""


def listing() -> str:
    """The text of ``ikaros-py graphs``."""
    lines = []
    for kind, how in (("graphs", "ikaros-py run NAME, validate NAME, copy NAME DIR"),
                      ("experiments", "ikaros-py sweep NAME --plot OUT.png, copy NAME DIR")):
        found = names(kind)
        folder = builtin_dir(kind)
        lines.append(f"{kind} ({how}; in {folder}):" if folder else f"{kind}: none installed")
        width = max((len(n) for n in found), default=0)
        for name, path in found.items():
            lines.append(f"  {name:{width}s}  {description(path)}")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


# -- copies ---------------------------------------------------------------------------
def references(path: Path) -> list[tuple[str, int, str]]:
    """The files a graph or spec names: (kind, line, text) for ``graph:`` of a spec or a
    group entry and each file entry of ``plugins:`` (import paths are not files)."""
    from .graph.yaml_lines import line_of, load_yaml_file
    doc, _ = load_yaml_file(path)
    refs = []
    if not isinstance(doc, dict):
        return refs
    if isinstance(doc.get("graph"), str):                            # a sweep spec
        refs.append(("graph", line_of(doc, "graph"), doc["graph"]))
    plugins = doc.get("plugins")
    if isinstance(plugins, list):
        for i, spec in enumerate(plugins):
            if isinstance(spec, str) and (spec.endswith(".py") or "/" in spec):
                refs.append(("plugin", line_of(plugins, i), spec))
    modules = doc.get("modules")
    if isinstance(modules, dict):
        for entry in modules.values():
            if isinstance(entry, dict) and isinstance(entry.get("graph"), str):
                refs.append(("graph", line_of(entry, "graph"), entry["graph"]))
    return refs


def copy(name: str, dest) -> list[Path]:
    """Copy the built-in graph or spec ``name`` (or any graph/spec file) into ``dest`` with
    every group file and plugin it uses, so that the copy runs from any folder.

    A reference inside the file's own folder keeps its relative path (``plugins/x.py``);
    one that leaves it (a spec's ``../graphs/multi_agent.yaml``) is copied beside the file
    and the reference rewritten on its line.  Files already in ``dest`` are refused
    (nothing is overwritten).  Returns the files written, the named one first."""
    source = Path(resolve_any(name))
    if not source.is_file():
        raise GraphError("file not found", str(source))
    dest = Path(dest)
    plan: dict[Path, tuple[Path, dict[int, tuple[str, str]]]] = {}     # target -> (source, line edits)
    _plan(source.resolve(), dest / source.name, plan, dest)
    clash = [str(t) for t in plan if t.exists()]
    if clash:
        raise GraphError(f"would overwrite {', '.join(clash)}: copy into an empty or new folder", str(dest))
    for target, (src, edits) in plan.items():
        target.parent.mkdir(parents=True, exist_ok=True)
        if not edits:
            shutil.copyfile(src, target)
            continue
        lines = src.read_text(encoding="utf-8").splitlines(keepends=True)
        for line, (old, new) in edits.items():
            lines[line - 1] = lines[line - 1].replace(old, new, 1)
        target.write_text("".join(lines), encoding="utf-8")
    return list(plan)


def _plan(src: Path, target: Path, plan: dict, dest: Path) -> None:
    if target in plan:
        return
    edits: dict[int, tuple[str, str]] = {}
    plan[target] = (src, edits)
    if src.suffix != ".yaml":
        return
    for kind, line, ref in references(src):
        if "${" in ref:
            raise GraphError(f"cannot copy a {kind} named by a substitution ({ref}): copy it by hand",
                             str(src), line)
        found, looked = find_beside_or_builtin(ref, src.parent)
        if found is None:
            raise GraphError(f"{kind} file not found: {ref} ({looked})", str(src), line)
        inside = not Path(ref).is_absolute() and ".." not in Path(ref).parts
        new_ref = ref if inside else found.name
        if new_ref != ref:
            edits[line] = (ref, new_ref)
        _plan(found.resolve(), target.parent / new_ref, plan, dest)
