"""``ikaros-py plot signals``: any recorded signals against time, one panel per signal.

Generic (no module knowledge): the signals are chosen by glob patterns over the recorded
names; time is the recording's ``rec.time`` axis in seconds.  A signal with more than
one value per tick draws one line per element (flattened, at most ``MAX_LINES``).
"""
from __future__ import annotations

import fnmatch

import numpy as np

from .errors import GraphError

MAX_LINES = 16


def plot_signals(rec, patterns, out, t_from=None, t_to=None, where=None) -> list[str]:
    """Draw the signals matching ``patterns`` between ``t_from`` and ``t_to`` (seconds) into ``out``.

    Returns the names drawn.  A pattern matching nothing, or an empty time range, is a
    GraphError naming what the recording holds.
    """
    names = []
    for pattern in patterns:
        hits = [n for n in rec if fnmatch.fnmatchcase(n, pattern)]
        if not hits:
            from .errors import did_you_mean
            raise GraphError(f"no recorded signal matches '{pattern}'{did_you_mean(pattern, rec)}; "
                             f"recorded: {', '.join(sorted(rec)) or 'nothing'}", where)
        names += [h for h in hits if h not in names]
    time = rec.time
    keep = np.ones(time.shape, bool)
    if t_from is not None:
        keep &= time >= t_from
    if t_to is not None:
        keep &= time <= t_to
    if not keep.any():
        span = f"{time[0]:g}..{time[-1]:g} s" if time.size else "no ticks"
        raise GraphError(f"no recorded tick between --from {t_from} and --to {t_to} (the recording spans {span})",
                         where)
    from matplotlib.figure import Figure          # the object API: no pyplot, no backend switched
    meaning = _Meaning(rec)
    fig = Figure(figsize=(8, 1.2 + 1.6 * len(names)))
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)
    t = time[keep]
    for ax, name in zip(axes[:, 0], names):
        values = np.asarray(rec[name])[keep].reshape(int(keep.sum()), -1).astype(np.float64)
        width = values.shape[1]
        labels = meaning.labels(name, tuple(np.asarray(rec[name]).shape[1:]))
        for j in range(min(width, MAX_LINES)):
            ax.plot(t, values[:, j], lw=1, label=labels[j] if width > 1 else None)
        ax.set_title(name, loc="left", fontsize=9)
        unit = meaning.unit(name)
        if unit:
            ax.set_ylabel(unit, fontsize=8)
        if 1 < width:
            ax.legend(fontsize=6, ncol=min(width, 4), loc="upper right",
                      title=f"first {MAX_LINES} of {width}" if width > MAX_LINES else None)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    return names


# What an element of a signal means, from what the recording and its graph say: the output's
# doc (its unit, "[x, y]" columns), the instance's `targets` rows, the row labels a `bodies`
# layer of the graph's views gives (guard 0, scout1, ...).  Anything not said: [i, j].
UNITS = [(r"\(m\)|\bmetres\b|\bworld m\b|, m\b", "m"), (r"\bm/s\b", "m/s"), (r"\brad/s\b", "rad/s"),
         (r"\brad\b|\bradians\b", "rad"), (r"\bpx\b|\bpixels\b", "px"), (r"\bin \[0, 1\]|\b0-1\b", "0–1"),
         (r"\(s\)|\bseconds\b", "s"), (r"\bdeg\b|\bdegrees\b", "deg")]


class _Meaning:
    def __init__(self, rec):
        meta = getattr(rec, "meta", {}) or {}
        self.params = meta.get("params", {}) or {}
        self.docs = self._docs(meta)
        self.rows = {}                                   # instance -> labels of its outputs' rows
        for view in meta.get("views", []) or []:
            for layer in view.get("layers", []) if isinstance(view, dict) else []:
                if isinstance(layer, dict) and layer.get("kind") == "bodies" and isinstance(layer.get("labels"), list) \
                        and isinstance(layer.get("output"), str):
                    self.rows.setdefault(layer["output"].rpartition(".")[0], [str(x) for x in layer["labels"]])

    @staticmethod
    def _docs(meta) -> dict:
        """output name -> its doc, from the classes of the recorded graph (if its file is still there)."""
        from pathlib import Path
        path = meta.get("graph")
        if not isinstance(path, str) or not Path(path).is_file():
            return {}
        try:
            from .graph import load_graph
            graph = load_graph(path)
        except (GraphError, OSError):
            return {}
        return {f"{n}.{port}": (o.doc or "") for n, inst in graph.instances.items()
                for port, o in inst.cls.outputs.items()}

    def unit(self, name: str) -> str:
        import re
        doc = self.docs.get(name, "")
        for pattern, unit in UNITS:
            if re.search(pattern, doc):
                return unit
        return ""

    def _targets(self, instance: str, n: int) -> list[str] | None:
        """Labels of n rows that are the instance's (or a sibling's in its group) ``targets``."""
        group = instance.rpartition(".")[0]
        candidates = [instance] + [i for i in self.params if i.rpartition(".")[0] == group and i != instance]
        for inst in candidates:
            targets = self.params.get(inst, {}).get("targets")
            if isinstance(targets, list) and len(targets) == n and all(isinstance(k, int) for k in targets):
                bodies = next(iter(self.rows.values()), None)
                if bodies and max(targets) < len(bodies):
                    return [bodies[k] for k in targets]
                return [f"target {k}" for k in targets]
        return None

    def labels(self, name: str, shape: tuple) -> list[str]:
        """One label per flattened element of a signal of per-tick ``shape``."""
        import itertools
        import re
        instance = name.rpartition(".")[0]
        doc = self.docs.get(name, "")
        axes = []
        for k, size in enumerate(shape):
            last = k == len(shape) - 1
            columns = re.search(r"\[([A-Za-z_][\w ]*(?:,\s*[A-Za-z_][\w ]*)+)\]", doc) if last else None
            named = [c.strip() for c in columns.group(1).split(",")] if columns else []
            if last and len(named) == size and (len(shape) > 1 or "per target" not in doc):
                axes.append(named)
                continue
            rows = self.rows.get(instance) if k == 0 else None
            if rows and len(rows) == size:
                axes.append(rows)
                continue
            axes.append((self._targets(instance, size) if k == 0 else None) or [f"[{i}]" for i in range(size)])
        return [" ".join(parts) for parts in itertools.product(*axes)] or [name]
