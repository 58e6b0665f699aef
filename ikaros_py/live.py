"""Changing parameters while a graph runs.

A module declares which parameters may change at run time (``Parameter(..., live=True)``).
:func:`set_live_parameters` takes a mapping ``{"INSTANCE.PARAM": value}`` (values as
``--set`` takes them: JSON/Python values, or text parsed like the command line), checks
every value with the parameter's own conversion, then stores them and calls each
module's ``parameters_changed``.  It is all or nothing: if any value is refused, every
module keeps its old values.  Call it only between ticks (the runtime's thread).
"""
from __future__ import annotations

from .errors import GraphError, did_you_mean
from .parameters import ConversionError, RawText
from .recording import jsonable


def live_parameters(net) -> dict[str, tuple]:
    """``"INSTANCE.PARAM"`` → (module, parameter name, Parameter) for every live parameter."""
    out = {}
    for name, mod in net.modules.items():
        for pname, decl in type(mod).parameters.items():
            if decl.live:
                out[f"{name}.{pname}"] = (mod, pname, decl)
    return out


def live_values(net) -> dict[str, dict]:
    """Every live parameter with its current value, type and doc (JSON-ready)."""
    return {key: {"value": jsonable(mod.__dict__.get(p)), "type": decl.describe_type(), "doc": decl.doc,
                  "choices": decl.choices}
            for key, (mod, p, decl) in live_parameters(net).items()}


def set_live_parameters(net, changes: dict) -> dict:
    """Apply ``changes`` atomically; returns ``{name: new value}`` (JSON-ready).

    Raises GraphError naming the first bad entry; nothing changed then.
    """
    if not isinstance(changes, dict) or not changes:
        raise GraphError("expected a mapping of INSTANCE.PARAM to values, e.g. {\"tracker.alpha\": 0.5}", None)
    table = live_parameters(net)
    converted = {}
    for key, value in changes.items():
        if key not in table:
            inst, _, param = str(key).rpartition(".")
            mod = net.modules.get(inst)
            if mod is not None and param in type(mod).parameters:
                raise GraphError(f"parameter '{key}' cannot change while running (its class does not declare "
                                 f"it live); live parameters: {', '.join(table) or 'none'}", None)
            raise GraphError(f"no live parameter '{key}'{did_you_mean(key, table)}", None)
        mod, pname, decl = table[key]
        raw = RawText(value) if isinstance(value, str) else value
        try:
            converted[key] = (mod, pname, decl.convert(raw, net.graph.tick_duration))
        except ConversionError as exc:
            raise GraphError(f"parameter '{key}' {exc}", None) from None
    by_module: dict = {}
    for mod, pname, value in converted.values():
        by_module.setdefault(mod, {})[pname] = value
    done = []
    try:
        for mod, values in by_module.items():
            old = {p: mod.__dict__.get(p) for p in values}
            mod.__dict__.update(values)
            done.append((mod, old))
            mod.parameters_changed(set(values))
    except GraphError as exc:
        for mod, old in reversed(done):        # restore, and let each module re-derive from the old values
            mod.__dict__.update(old)
            mod.parameters_changed(set(old))
        raise GraphError(exc.message if hasattr(exc, "message") else str(exc), None) from None
    return {key: jsonable(value) for key, (_, _, value) in converted.items()}
