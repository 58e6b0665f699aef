"""The module parameter ``rules``: this project's rules (``project``, the default) or the paper's.

A module with a rule that goes past the paper declares ``rules = rules_parameter()`` and
gives each rule parameter the paper's setting with ``default_when=paper(value)``.  Set
once for a whole graph (``--set rules=paper``, or ``params: {rules: paper}``), every module
that declares it inherits it, as the VisualFilters inherit ``obstacles``, and each rule
parameter then defaults to the paper's value.  A rule parameter set anywhere (file, group,
``--set``) still wins, so one rule can be studied on top of the paper's.

:func:`rule_rows` lists every rule of the given classes with both settings: the README's
table of rules is made from it (``python docs/rules.py``).
"""
from __future__ import annotations

from ikaros_py import Parameter

__all__ = ["RULES", "rules_parameter", "paper", "rule_rows"]

RULES = ("project", "paper")


def rules_parameter() -> Parameter:
    """The ``rules`` parameter a module with rules declares."""
    return Parameter(default="project", choices=list(RULES),
                     doc="project: this project's rules (each documented with its parameter); paper: every rule "
                         "parameter takes the paper's setting unless it is set itself (inherited from the graph: "
                         "--set rules=paper)")


def paper(value) -> dict:
    """``default_when`` for a rule parameter whose paper setting is ``value``."""
    return {"rules": {"paper": value}}


def rule_rows(classes) -> list[dict]:
    """One row per rule parameter of ``classes``: module, parameter, project and paper values, doc."""
    rows = []
    for cls in classes:
        for name, p in cls.parameters.items():
            table = p.default_when.get("rules")
            if table and "paper" in table:
                rows.append({"module": cls.__name__, "parameter": name, "project": p.default,
                             "paper": table["paper"], "doc": p.doc})
    return rows
