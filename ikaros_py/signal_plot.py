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
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(names), 1, sharex=True, squeeze=False,
                             figsize=(8, 1.2 + 1.6 * len(names)))
    t = time[keep]
    for ax, name in zip(axes[:, 0], names):
        values = np.asarray(rec[name])[keep].reshape(int(keep.sum()), -1).astype(np.float64)
        width = values.shape[1]
        for j in range(min(width, MAX_LINES)):
            ax.plot(t, values[:, j], lw=1, label=f"[{j}]" if width > 1 else None)
        ax.set_title(name, loc="left", fontsize=9)
        if 1 < width:
            ax.legend(fontsize=6, ncol=min(width, 8), loc="upper right",
                      title=f"first {MAX_LINES} of {width}" if width > MAX_LINES else None)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return names
