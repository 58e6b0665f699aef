"""The node-and-wire diagram of a graph, as SVG: the live page's ``svg#graph-diagram`` and
``ikaros-py graph -o x.svg`` are this one drawing.

Layout (computed here, in Python, so the page and the file agree): a layered layout over
the delay-0 order, nested by group.  Each group is a box laid out on its own: its
children (instances, and subgroups as one block each) are put in columns by the longest
delay-0 path among them, left to right, and stacked in a column in the order that keeps
wires short (one barycentre sweep).  A collapsed group is one box; wires to its members
end on it.  Sizes are in SVG user units (px at 100 %).

The SVG carries the hooks the page and its tests use: one ``<g data-module="NAME">`` per
visible instance, one ``<g data-connection="SRC.OUT->DST.IN">`` per drawn connection
(``data-delay``; delayed ones dashed and labelled), one ``<g data-group="NAME">`` per
group (``data-collapsed="true|false"``).  Everything is escaped: names come from a file.

Colours: :func:`unit_colors` gives each *unit* (a top-level group, or a top-level
instance) one colour; the page uses the same map for its plots, arena and legends.
"""
from __future__ import annotations

from html import escape

from .graph.model import Graph

NODE_W, NODE_H = 168, 42
COL_GAP, ROW_GAP = 56, 14
PAD, HEAD = 10, 22
# Groups take the first colours; red and green come last (the paper's guards are red, the
# pooled prediction green in the views that name them).
PALETTE = ["#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f",
           "#2ca02c", "#d62728", "#aec7e8", "#ffbb78", "#c5b0d5", "#c49c94", "#f7b6d2", "#9edae5"]


def unit_of(name: str) -> str:
    """The unit an instance or output name belongs to: its first dotted part."""
    return name.split(".", 1)[0]


def unit_colors(graph: Graph | None, views=(), units=()) -> dict[str, str]:
    """``{unit: "#rrggbb"}``: groups first, then top-level instances, in file order.

    A view layer or overlay whose outputs all belong to one unit and that names one
    colour claims that colour for its unit (so ``fusion.prediction`` drawn green makes
    ``fusion`` green everywhere); the others take the palette's next free colour.
    ``units``: names to colour when there is no graph (a recording alone).
    """
    order: list[str] = []
    if graph is not None:
        top_groups = [g for g in graph.groups if "." not in g]
        order = top_groups + [n for n in graph.instances if "." not in n and n not in top_groups]
    for u in units:
        if u not in order:
            order.append(u)
    claimed: dict[str, str] = {}
    for view in views or ():
        for part in list(view.get("layers", [])) + list(view.get("overlays", [])):
            outs = part.get("outputs") or ([part["output"]] if "output" in part else [])
            color = part.get("color")
            owners = {unit_of(o) for o in outs}
            if len(owners) == 1 and isinstance(color, str) and not any(c in outs[0] for c in "*?["):
                claimed.setdefault(owners.pop(), color)
    free = [c for c in PALETTE if c not in claimed.values()]
    out, k = {}, 0
    for u in order:
        if u in claimed:
            out[u] = claimed[u]
        else:
            out[u] = free[k % len(free)]
            k += 1
    return out


class _Block:
    """A laid-out box: an instance, a collapsed group, or an expanded group with children."""

    def __init__(self, kind, name, w=NODE_W, h=NODE_H):
        self.kind, self.name, self.w, self.h = kind, name, w, h
        self.children: list[_Block] = []
        self.x = self.y = 0.0

    def place(self, x, y):
        dx, dy = x - self.x, y - self.y
        self.x, self.y = x, y
        for c in self.children:
            c.place(c.x + dx, c.y + dy)

    def walk(self):
        yield self
        for c in self.children:
            yield from c.walk()


def _parent(group: str) -> str:
    return group.rpartition(".")[0]


def layout(graph: Graph, expand="all") -> tuple[_Block, dict[str, _Block]]:
    """The laid-out top block and ``{instance: block drawing it}`` (an instance hidden in a
    collapsed group maps to that group's box).  ``expand``: "all", or the set of groups open."""
    import networkx as nx

    groups = list(graph.groups)
    open_ = set(groups) if expand == "all" else set(expand)

    def shown_as(inst_name: str, within: str) -> str:
        """The child of group ``within`` that contains instance ``inst_name``."""
        g = graph.instances[inst_name].group
        if g == within:
            return inst_name
        while _parent(g) != within:
            g = _parent(g)
        return "group:" + g

    def inside(inst_name: str, group: str) -> bool:
        g = graph.instances[inst_name].group
        return group == "" or g == group or g.startswith(group + ".")

    def build(group: str) -> _Block:
        block = _Block("group", group)
        kids: dict[str, _Block] = {}
        for name, inst in graph.instances.items():
            if inst.group == group:
                kids[name] = _Block("module", name)
        for g in groups:
            if _parent(g) == group:
                kids["group:" + g] = build(g) if g in open_ else _Block("collapsed", g)
        dag = nx.DiGraph()
        dag.add_nodes_from(kids)
        for c in graph.connections:
            if c.delay == 0 and inside(c.source, group) and inside(c.target, group):
                a, b = shown_as(c.source, group), shown_as(c.target, group)
                if a != b:
                    dag.add_edge(a, b)
        cond = nx.condensation(dag)            # a contracted group may close a loop: keep it in one column
        rank = {}
        for node in nx.topological_sort(cond):
            preds = [rank[p] for p in cond.predecessors(node)]
            rank[node] = max(preds) + 1 if preds else 0
        columns: dict[int, list[str]] = {}
        for key in kids:                          # file order first
            columns.setdefault(rank[cond.graph["mapping"][key]], []).append(key)
        pos: dict[str, float] = {}
        x = PAD if group else 0
        top = HEAD if group else 0
        height = 0.0
        for r in sorted(columns):
            col = columns[r]
            for i, key in enumerate(col):        # barycentre of what feeds it, else its place
                ps = [pos[p] for p in dag.predecessors(key) if p in pos]
                pos.setdefault(key, sum(ps) / len(ps) if ps else float(i))
            col.sort(key=lambda k: pos[k])
            y = top
            for i, key in enumerate(col):
                kid = kids[key]
                kid.place(x, y)
                pos[key] = float(i)
                y += kid.h + ROW_GAP
            height = max(height, y - ROW_GAP - top)
            x += max(kids[k].w for k in col) + COL_GAP
        block.children = list(kids.values())
        block.w = max(NODE_W, x - COL_GAP + (PAD if group else 0))
        block.h = max(NODE_H, top + height + (PAD if group else 0))
        return block

    top = build("")
    where: dict[str, _Block] = {}
    for b in top.walk():
        if b.kind == "module":
            where[b.name] = b
        elif b.kind == "collapsed":
            for name in graph.instances:
                if inside(name, b.name):
                    where[name] = b
    return top, where


def _port_y(block: _Block, names: list, name: str) -> float:
    if block.kind != "module" or name not in names:
        return block.y + block.h / 2
    return block.y + block.h * (names.index(name) + 1) / (len(names) + 1)


def to_svg(graph: Graph, expand="all", colors: dict | None = None, margin: float = 16) -> str:
    """The diagram as an SVG document (``expand``: "all" or the set of open groups)."""
    colors = unit_colors(graph, graph.views) if colors is None else colors
    top, where = layout(graph, expand)
    width, height = top.w + 2 * margin, top.h + 2 * margin + 14
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" id="graph-diagram" width="{width:.0f}" '
             f'height="{height:.0f}" viewBox="{-margin:.0f} {-margin:.0f} {width:.0f} {height:.0f}" '
             'font-family="system-ui, Helvetica, sans-serif" font-size="12">',
             "<style>.wire path{fill:none;stroke:#64748b;stroke-width:1.2}"
             ".wire.delayed path{stroke-dasharray:5 3}.wire:hover path{stroke:#2563eb;stroke-width:2.4}"
             ".node rect{stroke:#334155}.node:hover rect{stroke:#2563eb;stroke-width:2}"
             ".group[data-collapsed=false]>rect{fill:#f8fafc;fill-opacity:.6;stroke:#94a3b8;stroke-dasharray:4 2}"
             ".group .head{cursor:pointer;font-weight:600}.delay{font-size:10px;fill:#b45309}"
             "[data-module],[data-collapsed=true]{cursor:pointer}</style>",
             '<defs><marker id="arrow" viewBox="0 0 8 8" refX="7" refY="4" markerWidth="7" markerHeight="7" '
             'orient="auto-start-reverse"><path d="M0,0 L8,4 L0,8 z" fill="#64748b"/></marker></defs>']

    def color(name):
        return colors.get(unit_of(name), "#cbd5e1")

    for b in top.walk():                         # group boxes under everything
        if b.kind == "group" and b.name:
            short = escape(b.name.rpartition(".")[2])
            parts.append(f'<g class="group" data-group="{escape(b.name)}" data-collapsed="false">'
                         f'<rect x="{b.x:.1f}" y="{b.y:.1f}" width="{b.w:.1f}" height="{b.h:.1f}" rx="8" '
                         f'style="stroke:{color(b.name)}"/>'
                         f'<text class="head" x="{b.x + 8:.1f}" y="{b.y + 15:.1f}" fill="{color(b.name)}">'
                         f'&#9662; {short}</text></g>')
    for c in graph.connections:
        a, z = where[c.source], where[c.target]
        if a is z and a.kind == "collapsed":
            continue                              # inside a closed group
        src = graph.instances[c.source].cls
        dst = graph.instances[c.target].cls
        x1, y1 = a.x + a.w, _port_y(a, list(src.outputs), c.output)
        x2, y2 = z.x, _port_y(z, list(dst.inputs), c.input)
        if x2 > x1 + 4:
            k = max(24.0, (x2 - x1) / 2)
            d = f"M{x1:.1f},{y1:.1f} C{x1 + k:.1f},{y1:.1f} {x2 - k:.1f},{y2:.1f} {x2:.1f},{y2:.1f}"
            mx, my = (x1 + x2) / 2, (y1 + y2) / 2
        else:                                     # backwards (a delayed loop): round under both
            low = max(a.y + a.h, z.y + z.h) + 18
            d = (f"M{x1:.1f},{y1:.1f} C{x1 + 40:.1f},{y1:.1f} {x1 + 40:.1f},{low:.1f} {(x1 + x2) / 2:.1f},{low:.1f} "
                 f"S{x2 - 40:.1f},{y2:.1f} {x2:.1f},{y2:.1f}")
            mx, my = (x1 + x2) / 2, low - 3
        key = f"{c.source_port}->{c.target_port}"
        label = f"{c.source_port} → {c.target_port}" + (f" (delay {c.delay})" if c.delay else "")
        parts.append(f'<g class="wire{" delayed" if c.delay else ""}" data-connection="{escape(key)}" '
                     f'data-delay="{c.delay}"><title>{escape(label)}</title>'
                     f'<path d="{d}" marker-end="url(#arrow)"/>'
                     + (f'<text class="delay" x="{mx:.1f}" y="{my:.1f}" text-anchor="middle">'
                        f'delay {c.delay}</text>' if c.delay else "") + "</g>")
    for b in top.walk():
        if b.kind == "module":
            inst = graph.instances[b.name]
            parts.append(f'<g class="node" data-module="{escape(b.name)}"><title>{escape(b.name)} '
                         f'({escape(inst.class_name)})</title>'
                         f'<rect x="{b.x:.1f}" y="{b.y:.1f}" width="{b.w:.1f}" height="{b.h:.1f}" rx="5" '
                         'fill="#fff"/>'
                         f'<rect x="{b.x:.1f}" y="{b.y:.1f}" width="{b.w:.1f}" height="{b.h:.1f}" rx="5" '
                         f'fill="{color(b.name)}" fill-opacity="0.18"/>'
                         f'<rect x="{b.x:.1f}" y="{b.y:.1f}" width="5" height="{b.h:.1f}" fill="{color(b.name)}" '
                         'stroke="none"/>'
                         f'<text x="{b.x + 12:.1f}" y="{b.y + 17:.1f}" font-weight="600">'
                         f'{escape(_fit(b.name.rpartition(".")[2], 22))}</text>'
                         f'<text x="{b.x + 12:.1f}" y="{b.y + 33:.1f}" fill="#475569" font-size="11">'
                         f'{escape(_fit(inst.class_name, 24))}</text></g>')
        elif b.kind == "collapsed":
            n = sum(1 for i in graph.instances.values() if i.group == b.name or i.group.startswith(b.name + "."))
            parts.append(f'<g class="group" data-group="{escape(b.name)}" data-collapsed="true">'
                         f'<title>{escape(b.name)}: {n} modules (click to open)</title>'
                         f'<rect x="{b.x:.1f}" y="{b.y:.1f}" width="{b.w:.1f}" height="{b.h:.1f}" rx="8" '
                         'fill="#fff"/>'
                         f'<rect x="{b.x:.1f}" y="{b.y:.1f}" width="{b.w:.1f}" height="{b.h:.1f}" rx="8" '
                         f'fill="{color(b.name)}" fill-opacity="0.28" stroke="{color(b.name)}" stroke-width="2"/>'
                         f'<text class="head" x="{b.x + 10:.1f}" y="{b.y + 17:.1f}">&#9656; '
                         f'{escape(_fit(b.name.rpartition(".")[2], 20))}</text>'
                         f'<text x="{b.x + 10:.1f}" y="{b.y + 33:.1f}" fill="#475569" font-size="11">'
                         f'group, {n} modules</text></g>')
    parts.append(f'<text x="0" y="{top.h + 14:.0f}" fill="#64748b" font-size="10">'
                 f'{escape(graph.path or "")}: {len(graph.instances)} modules, {len(graph.connections)} '
                 'connections; dashed = delayed</text>')
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def _fit(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 1] + "…"
