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


def to_dot(graph: Graph) -> str:
    tree = _tree(graph)
    lines = ["digraph ikaros {", "  rankdir=LR;", "  node [shape=box, fontname=Helvetica];"]

    def emit(group, indent):
        insts, subs = tree[group]
        for inst in insts:
            short = inst.name.rpartition(".")[2]
            lines.append(f'{indent}{_node_id(inst.name)} [label="{short}\\n({inst.class_name})"];')
        for sub in subs:
            lines.append(f'{indent}subgraph cluster_{_node_id(sub)} {{')
            lines.append(f'{indent}  label="{sub.rpartition(".")[2]}"; style=rounded;')
            emit(sub, indent + "  ")
            lines.append(f"{indent}}}")

    emit("", "  ")
    for c in graph.connections:
        attrs = f'label="{c.output}→{c.input}"'
        if c.delay:
            attrs += f', style=dashed, label="{c.output}→{c.input} (delay {c.delay})"'
        lines.append(f"  {_node_id(c.source)} -> {_node_id(c.target)} [{attrs}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def to_mermaid(graph: Graph) -> str:
    tree = _tree(graph)
    lines = ["flowchart LR"]

    def emit(group, indent):
        insts, subs = tree[group]
        for inst in insts:
            short = inst.name.rpartition(".")[2]
            lines.append(f'{indent}{_node_id(inst.name)}["{short}<br/>{inst.class_name}"]')
        for sub in subs:
            lines.append(f'{indent}subgraph {_node_id(sub)}["{sub.rpartition(".")[2]}"]')
            emit(sub, indent + "  ")
            lines.append(f"{indent}end")

    emit("", "  ")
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
