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
    """Fallback without Graphviz: a layered layout, groups tinted by colour."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(graph.instances)
    for c in graph.connections:
        g.add_edge(c.source, c.target, delay=c.delay)
    dag = nx.DiGraph([(u, v) for u, v, d in g.edges(data=True) if d["delay"] == 0])
    dag.add_nodes_from(g)
    for layer, nodes in enumerate(nx.topological_generations(dag)):
        for n in nodes:
            g.nodes[n]["layer"] = layer
    pos = nx.multipartite_layout(g, subset_key="layer")
    groups = sorted({i.group for i in graph.instances.values()})
    cmap = plt.get_cmap("tab20")
    colours = [cmap(groups.index(graph.instances[n].group) % 20) for n in g]
    fig, ax = plt.subplots(figsize=(max(6, len(g) * 0.9), max(4, len(g) * 0.5)))
    nx.draw_networkx_nodes(g, pos, node_color=colours, node_shape="s", node_size=1200, ax=ax)
    nx.draw_networkx_labels(g, pos, {n: f"{n}\n{graph.instances[n].class_name}" for n in g}, font_size=7, ax=ax)
    solid = [(u, v) for u, v, d in g.edges(data=True) if d["delay"] == 0]
    dashed = [(u, v) for u, v, d in g.edges(data=True) if d["delay"] > 0]
    nx.draw_networkx_edges(g, pos, edgelist=solid, ax=ax, arrows=True)
    nx.draw_networkx_edges(g, pos, edgelist=dashed, style="dashed", ax=ax, arrows=True,
                           connectionstyle="arc3,rad=0.3")
    ax.set_axis_off()
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
