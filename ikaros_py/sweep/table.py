"""The results table, ``OUT/results.csv``: the rows of every complete run, in the spec's order.

The kernel puts the columns ``run, variant, seed`` and one ``NAME.PARAM`` column per
overridden parameter in front of a results function's columns; the file is the same
whatever the number of workers or the pool.
"""
from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

from .spec import Run, runs_of

ID_COLUMNS = ("run", "variant", "seed")


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value, separators=(",", ":"))
    return str(value)


class ResultsTable:
    """The rows of every complete run, kept in the spec's run order and written as a whole."""

    def __init__(self, spec: dict, path: Path):
        self.path = path
        self.order = [r.id for r in runs_of(spec)]
        self.params = list(dict.fromkeys(k for o in spec["variants"].values() for k in o))
        self.variants = spec["variants"]
        self.rows: dict[str, list[dict]] = {}

    def load_existing(self, keep: set) -> None:
        """Rows of earlier runs (``--resume``) as the text they were written as.  A file cut
        short loses its last, partial line (every row the table writes ends in a newline)
        and any row with fewer cells than the header; a file that cannot be read gives no
        rows (``rebuild`` makes them again from the recordings)."""
        try:
            text = self.path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            return
        if not text.endswith("\n"):
            text = text[: text.rfind("\n") + 1]
        try:
            for row in csv.DictReader(io.StringIO(text, newline="")):
                if None in row or None in row.values():       # too many or too few cells
                    continue
                if row.get("run") in keep:
                    self.rows.setdefault(row["run"], []).append(row)
        except csv.Error:
            self.rows.clear()

    def add(self, run: Run, rows: list[dict]) -> None:
        head = {"run": run.id, "variant": run.variant, "seed": run.seed}
        head.update({p: self.variants[run.variant].get(p) for p in self.params})
        self.rows[run.id] = [{**head, **{k: v for k, v in r.items() if k not in head}} for r in rows]

    def columns(self) -> list[str]:
        cols = list(ID_COLUMNS) + self.params
        for run_id in self.order:
            for row in self.rows.get(run_id, []):
                cols += [k for k in row if k not in cols]
        return cols

    def write(self) -> None:
        buf = io.StringIO()
        cols = self.columns()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(cols)
        for run_id in self.order:
            for row in self.rows.get(run_id, []):
                writer.writerow([_cell(row.get(c)) for c in cols])
        tmp = self.path.with_suffix(".tmp")
        try:
            tmp.write_text(buf.getvalue(), encoding="utf-8")
            os.replace(tmp, self.path)
        except OSError:
            tmp.unlink(missing_ok=True)
            raise
