"""Drawings of a graph's wiring: Graphviz DOT, Mermaid, or PNG.

Groups become clusters (subgraphs); delayed connections are dashed and labelled.
"""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from .errors import GraphError
from .graph.model import Graph


def _node_id(name: str) -> str:
    return name.replace(".", "__")


def _tree(graph: Graph):
    """{group: ([instances], [subgroups])} with '' the top level."""
    tree = {"": ([], [])}
    for g in graph.groups:
        tree.setdefault(g, ([], []))
    for g in graph.groups:
        parent = g.rpartition(".")[0]
        tree.setdefault(parent, ([], []))[1].append(g)
    for inst in graph.instances.values():
        tree.setdefault(inst.group, ([], []))[0].append(inst)
    return tree


def _walk(graph: Graph):
    """The groups tree in drawing order: ("node", inst, depth), ("open"/"close", group, depth)."""
    tree = _tree(graph)

    def walk(group, depth):
        insts, subs = tree[group]
        for inst in insts:
            yield "node", inst, depth
        for sub in subs:
            yield "open", sub, depth
            yield from walk(sub, depth + 1)
            yield "close", sub, depth

    return walk("", 1)


def _short(name: str) -> str:
    return name.rpartition(".")[2]


def _tree_lines(graph: Graph, node, open_group, close_group) -> list[str]:
    """The instances and groups as lines, indented by depth: ``node(spec)`` and
    ``open_group(name)`` give a list of lines each, ``close_group`` is the closing lines."""
    lines = []
    for kind, item, depth in _walk(graph):
        made = node(item) if kind == "node" else open_group(item) if kind == "open" else close_group
        lines += ["  " * depth + line for line in made]
    return lines


def to_dot(graph: Graph) -> str:
    lines = ["digraph ikaros {", "  rankdir=LR;", "  node [shape=box, fontname=Helvetica];"]
    lines += _tree_lines(
        graph,
        lambda n: [f'{_node_id(n.name)} [label="{_short(n.name)}\\n({n.class_name})"];'],
        lambda g: [f"subgraph cluster_{_node_id(g)} {{", f'  label="{_short(g)}"; style=rounded;'],
        ["}"])
    for c in graph.connections:
        delay = f" (delay {c.delay})" if c.delay else ""
        style = ", style=dashed" if c.delay else ""
        lines.append(f'  {_node_id(c.source)} -> {_node_id(c.target)} [label="{c.output}→{c.input}{delay}"{style}];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def to_mermaid(graph: Graph) -> str:
    lines = ["flowchart LR"]
    lines += _tree_lines(graph,
                         lambda n: [f'{_node_id(n.name)}["{_short(n.name)}<br/>{n.class_name}"]'],
                         lambda g: [f'subgraph {_node_id(g)}["{_short(g)}"]'],
                         ["end"])
    for c in graph.connections:
        label = f"{c.output}→{c.input}" + (f" (delay {c.delay})" if c.delay else "")
        arrow = "-.->" if c.delay else "-->"
        lines.append(f'  {_node_id(c.source)} {arrow}|"{label}"| {_node_id(c.target)}')
    return "\n".join(lines) + "\n"


def write_drawing(graph: Graph, out) -> None:
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix in (".dot", ".gv"):
        out.write_text(to_dot(graph))
    elif suffix in (".mmd", ".mermaid"):
        out.write_text(to_mermaid(graph))
    elif suffix == ".svg":                  # the live page's diagram (ikaros_py/diagram.py)
        from .diagram import to_svg
        out.write_text(to_svg(graph), encoding="utf-8")
    elif suffix in (".png", ".svg", ".pdf"):
        dot = shutil.which("dot")
        if dot:
            subprocess.run([dot, f"-T{suffix[1:]}", "-o", str(out)], input=to_dot(graph).encode(), check=True)
        else:
            _draw_matplotlib(graph, out)
    else:
        raise GraphError(f"unknown drawing format '{suffix}': use .dot, .mmd, .png, .svg or .pdf", str(out))


def _draw_matplotlib(graph: Graph, out: Path) -> None:
    """Fallback without Graphviz: modules as labelled boxes in columns of their delay-0 depth,
    each top-level group a tinted band of its own; one arrow per connected pair of modules
    (with the number of wires when several), arrowheads at the box edges, delayed ones dashed."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import FancyBboxPatch

    pos, bands = _png_layout(graph)
    columns = max((c for c, _ in pos.values()), default=0) + 1
    rows = max((r for _, r in pos.values()), default=0) + 1
    width, height = 1.0 + 2.3 * columns, 0.8 + 0.75 * rows
    scale = min(1.0, 60.0 / max(width, height))           # the swarm's 200 modules stay a drawable image
    fig = Figure(figsize=(width * scale, height * scale))
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(-0.6, columns - 0.4)
    ax.set_ylim(rows - 0.4, -0.7)
    ax.set_axis_off()
    cmap = matplotlib.colormaps["tab20"]
    for k, (group, top, bottom) in enumerate(bands):
        if group:
            ax.add_patch(FancyBboxPatch((-0.5, top - 0.42), columns - 0.0, bottom - top + 0.84,
                                        boxstyle="round,pad=0,rounding_size=0.1", fc=cmap(2 * k % 20 + 1),
                                        ec="none", alpha=0.35, zorder=0))
            ax.text(-0.48, top - 0.38, group, fontsize=8 * scale, va="top", ha="left", color="0.25", zorder=1)
    boxes = {}
    for name, (c, r) in pos.items():
        inst = graph.instances[name]
        label = f"{_short(name)}\n{inst.class_name}"
        boxes[name] = ax.text(c, r, label, ha="center", va="center", fontsize=8 * scale, zorder=3,
                              bbox={"boxstyle": "round,pad=0.3", "fc": "white", "ec": "0.3", "lw": 0.8})
    wires = {}
    for conn in graph.connections:
        key = (conn.source, conn.target, conn.delay > 0)
        wires.setdefault(key, []).append(conn)
    fig.canvas.draw()                   # the boxes' sizes are known now: arrows end at their edges
    to_data = ax.transData.inverted()
    extent = {n: to_data.transform(t.get_bbox_patch().get_window_extent()) for n, t in boxes.items()}
    for (src, dst, delayed), conns in wires.items():
        same_column = pos[src][0] == pos[dst][0]
        bend = 0.35 if delayed or same_column or pos[src][0] > pos[dst][0] else 0.06
        start = _edge(pos[src], pos[dst], extent[src])
        end = _edge(pos[dst], pos[src], extent[dst])
        ax.annotate("", xy=end, xytext=start, zorder=2,
                    arrowprops={"arrowstyle": "-|>", "mutation_scale": 11 * scale, "lw": 0.9,
                                "color": "0.45" if delayed else "0.15", "ls": "--" if delayed else "-",
                                "shrinkA": 1, "shrinkB": 1, "connectionstyle": f"arc3,rad={bend}"})
        if len(conns) > 1:
            (x0, y0), (x1, y1) = pos[src], pos[dst]
            ax.text((x0 + x1) / 2, (y0 + y1) / 2 - 0.1, f"×{len(conns)}", fontsize=6 * scale, color="0.35",
                    ha="center", zorder=2)
    ax.text(columns - 0.45, rows - 0.45, "solid: delay 0; dashed: delayed; ×n: n wires", fontsize=7 * scale,
            ha="right", va="bottom", color="0.35")
    fig.savefig(out, dpi=110)


def _edge(centre, toward, box):
    """Where the segment from ``centre`` toward ``toward`` leaves the axis-aligned ``box``
    ([[x0, y0], [x1, y1]] in data units).  (Matplotlib's own clipping at a patch drops the
    arrowhead of a curved arrow, so the ends are computed here.)"""
    (x0, y0), (x1, y1) = box
    cx, cy = centre
    dx, dy = toward[0] - cx, toward[1] - cy
    half_w, half_h = abs(x1 - x0) / 2, abs(y1 - y0) / 2
    t = min(half_w / abs(dx) if dx else float("inf"), half_h / abs(dy) if dy else float("inf"), 1.0)
    return cx + t * dx, cy + t * dy


def _png_layout(graph: Graph):
    """(column, row) of every instance, and the bands: (top-level group, first row, last row).

    Columns are the delay-0 depth (longest path from a source); each top-level group (and
    the ungrouped modules) gets rows of its own, its modules of one column stacked."""
    import networkx as nx

    dag = nx.DiGraph()
    dag.add_nodes_from(graph.instances)
    dag.add_edges_from((c.source, c.target) for c in graph.connections if c.delay == 0)
    depth = {}
    for n in nx.topological_sort(dag):
        depth[n] = max((depth[p] + 1 for p in dag.predecessors(n)), default=0)
    order = []
    for name in graph.instances:                         # top-level groups in graph order
        top = name.partition(".")[0] if "." in name else ""
        if top not in order:
            order.append(top)
    pos, bands, row = {}, [], 0
    for top in order:
        members = [n for n in graph.instances if (n.partition(".")[0] if "." in n else "") == top]
        stacked = {}
        for n in members:
            stacked.setdefault(depth[n], []).append(n)
        height = max(len(v) for v in stacked.values())
        for col, names in stacked.items():
            for k, n in enumerate(names):
                pos[n] = (col, row + k)
        bands.append((top, row, row + height - 1))
        row += height
    return pos, bands
