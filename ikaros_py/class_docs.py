"""Documentation of module classes: what ``ikaros-py describe`` prints.

``describe_class`` gives a class's description, ports, parameters and declared state as
plain text; ``describe_markdown`` the same as a Markdown section (``describe --all
--markdown`` writes docs/modules.md with it).  Classes, not graphs: the live page's
``/api/graph`` JSON of a graph's wiring is ``view/describe.py``'s.
"""
from __future__ import annotations

from .module import declared_state


def describe_class(cls) -> str:
    """A module class as text: its docstring, inputs, outputs, parameters and declared state."""
    lines = [f"{cls.__name__}", ""]
    doc = (cls.__doc__ or "").strip()
    if doc:
        lines += ["  " + line.strip() for line in doc.splitlines()] + [""]
    if cls.inputs:
        lines.append("inputs:")
        for name, p in cls.inputs.items():
            dtype = f" {p.dtype}" if p.dtype else ""
            opt = " (optional)" if p.optional else ""
            lines.append(f"  {name:18s} {p.describe_shape()}{dtype}{opt}  {p.doc}")
    if cls.outputs:
        lines.append("outputs:")
        for name, p in cls.outputs.items():
            lines.append(f"  {name:18s} {p.describe_shape()} {p.dtype}  {p.doc}")
    if cls.parameters:
        lines.append("parameters:")
        for name, p in cls.parameters.items():
            default = "(required)" if p.required else f"= {p.default!r}" if not hasattr(p.default, "tolist") \
                else f"= {p.default.tolist()!r}"
            lines.append(f"  {name:18s} {p.describe_type():12s} {default}{_when(p)}  {p.doc}")
    held = declared_state(cls)
    if held:
        lines.append("state (saved with --save-state and checkpoints, besides outputs and rng):")
        for name, p in held.items():
            lines.append(f"  {name:18s} {p.doc}")
    return "\n".join(lines)


def _when(p) -> str:
    """The defaults that follow another parameter (``default_when``), as `` (rules=paper: 0)``."""
    return "".join(f" ({other}={value}: {d!r})" for other, table in p.default_when.items()
                   for value, d in table.items())


def describe_markdown(cls, origin: str) -> str:
    """The same as describe_class, as a Markdown section (for docs/modules.md)."""
    def esc(text):
        return str(text).replace("|", "\\|")
    lines = [f"## {cls.__name__}", "", f"`{origin}`", ""]
    doc = (cls.__doc__ or "").strip()
    if doc:
        lines += [" ".join(line.strip() for line in doc.splitlines()), ""]
    for title, table in (("Inputs", cls.inputs), ("Outputs", cls.outputs)):
        if table:
            lines += [f"| {title.lower()[:-1]} | shape | dtype | |", "|---|---|---|---|"]
            for name, p in table.items():
                extra = " (optional)" if getattr(p, "optional", False) else ""
                extra += " (multiple)" if getattr(p, "multiple", False) else ""
                lines.append(f"| `{name}`{extra} | {esc(p.describe_shape())} | {p.dtype or 'from source'} | {esc(p.doc)} |")
            lines.append("")
    if cls.parameters:
        lines += ["| parameter | type | default | |", "|---|---|---|---|"]
        for name, p in cls.parameters.items():
            default = "required" if p.required else (p.default.tolist() if hasattr(p.default, "tolist") else p.default)
            lines.append(f"| `{name}` | {esc(p.describe_type())} | `{esc(default)}`{esc(_when(p))} | {esc(p.doc)} |")
        lines.append("")
    from .module import declared_state
    held = declared_state(cls)
    if held:                  # as describe_class: what --save-state and checkpoints keep
        lines += ["| state (saved with --save-state and checkpoints, besides outputs and rng) | |", "|---|---|"]
        lines += [f"| `{name}` | {esc(p.doc)} |" for name, p in held.items()]
        lines.append("")
    return "\n".join(lines)
