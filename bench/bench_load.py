"""Loading big graphs: YAML parsing, and shape propagation in any listing order.

    python bench/bench_load.py [--modules 10000]

Two ratios, each against a baseline measured in the same run (best of three):

- the graph loader's YAML (libyaml's parser, line marks kept) against PyYAML's pure-Python
  SafeLoader on the same text (target: well under 1; it was the pure-Python loader);
- loading and building a chain of Scale modules listed against the data flow (every module
  before its source) against the same chain listed in order (target ~1: shape propagation
  is a worklist, linear in either order; sweeping until nothing changed was quadratic).
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import yaml

from ikaros_py import Runtime, load_graph
from ikaros_py.graph.yaml_lines import load_yaml_text

from bench_scheduler import best          # best of n, the benches' shared timer (bench/ is on sys.path)


def chain(n: int, reverse: bool) -> str:
    names = list(range(1, n))
    if reverse:
        names.reverse()
    return ("modules:\n  m0: {class: Constant}\n" + "".join(f"  m{i}: {{class: Scale}}\n" for i in names) +
            "connections:\n" + "".join(f"  - {{from: m{i - 1}.y, to: m{i}.x}}\n" for i in names))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modules", type=int, default=10000)
    args = ap.parse_args()
    text = chain(args.modules, reverse=False)
    ours = best(lambda: load_yaml_text(text, "chain.yaml"), 3)
    pure = best(lambda: yaml.load(text, Loader=yaml.SafeLoader), 3)  # noqa: S506 - the baseline
    print(f"YAML, {args.modules} modules: ours {ours:.2f} s, pure-Python SafeLoader {pure:.2f} s, "
          f"ratio {ours / pure:.2f}")
    folder = Path(tempfile.mkdtemp(prefix="bench_load"))
    times = {}
    for order in ("in order", "against the data flow"):
        path = folder / f"{order.replace(' ', '_')}.yaml"
        path.write_text(chain(args.modules, reverse=order != "in order"))
        times[order] = best(lambda path=path: Runtime(load_graph(path)).close(), 3)
    a, b = times["in order"], times["against the data flow"]
    print(f"load + build, {args.modules}-module chain: in order {a:.2f} s, against the data flow {b:.2f} s, "
          f"ratio {b / a:.2f}")


if __name__ == "__main__":
    main()
