"""The README's table of rules, made from the modules' own declarations.

    python docs/rules.py            # print the table (Markdown)
    python docs/rules.py --write    # put it into README.md between its markers
    python docs/rules.py --check    # exit 1 if README.md's table is not what the modules declare

Every rule parameter declares its paper setting (``default_when=paper(value)``,
``ikaros_py/modules/rules.py``); ``--set rules=paper`` gives all of them at once.
"""
from __future__ import annotations

import sys

# docs/ first on sys.path would let docs/numbers.py stand in for the standard library's `numbers`
if sys.path and sys.path[0] and __file__.startswith(sys.path[0]):
    del sys.path[0]

import argparse  # noqa: E402
from pathlib import Path  # noqa: E402

from ikaros_py.modules.attention.attentive_tracker import AttentiveTracker  # noqa: E402
from ikaros_py.modules.attention.epistemic_action import EpistemicAction  # noqa: E402
from ikaros_py.modules.robots.cooperative_fusion import CooperativeFusion  # noqa: E402
from ikaros_py.modules.robots.visual_filter import VisualFilter  # noqa: E402
from ikaros_py.modules.rules import rule_rows  # noqa: E402
from ikaros_py.modules.vision.color_tracker import ColorTracker  # noqa: E402
from ikaros_py.modules.vision.motion_tracker import MotionTracker  # noqa: E402

README = Path(__file__).resolve().parents[1] / "README.md"
BEGIN, END = "<!-- rules table: python docs/rules.py --write -->", "<!-- end of the rules table -->"
CLASSES = (AttentiveTracker, EpistemicAction, VisualFilter, CooperativeFusion, ColorTracker, MotionTracker)


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if v == float("inf"):
        return ".inf"
    return str(v)


def table() -> str:
    lines = ["| module | parameter | this project (default) | the paper (`rules: paper`) | the rule |",
             "|---|---|---|---|---|"]
    for r in rule_rows(CLASSES):
        doc = r["doc"].replace("|", "\\|")
        lines.append(f"| {r['module']} | `{r['parameter']}` | `{_value(r['project'])}` | `{_value(r['paper'])}` "
                     f"| {doc} |")
    return "\n".join(lines)


def replaced(text: str) -> str:
    a, b = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[:a] + "\n" + table() + "\n" + text[b:]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write the table into README.md")
    ap.add_argument("--check", action="store_true", help="exit 1 if README.md's table differs")
    args = ap.parse_args(argv)
    text = README.read_text()
    if args.write:
        README.write_text(replaced(text))
    elif args.check:
        if replaced(text) != text:
            print("README.md: the rules table is not what the modules declare: run python docs/rules.py --write")
            return 1
    else:
        print(table())
    return 0


if __name__ == "__main__":
    sys.exit(main())
