"""Draw a network: the authoring view (neurons clustered by instance) or the flat view.

DOT is written directly (no extra dependency); SVG/PNG use graphviz's ``dot`` when it is on the
PATH, otherwise networkx positions drawn with matplotlib (headless, Agg).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np

from . import fileio
from .errors import Loc, SNSError
from .graph import NetworkGraph


def _q(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_dot(g: NetworkGraph, view: str = "authoring", max_edges: int = 20000) -> str:
    """DOT text. Excitatory synapses (E_syn above the post rest) end in arrows, inhibitory in dots."""
    lines = ["digraph sns {", "  rankdir=LR; node [shape=circle, fontsize=9]; edge [fontsize=7];"]
    E_r = g.neurons["E_r"]
    nap = g.has_nap
    if view == "authoring":
        tree: dict[str, list[int]] = {}
        for i, inst in enumerate(g.neuron_instance):
            tree.setdefault(inst, []).append(i)
        # nested clusters following the instance hierarchy
        paths = sorted(set(g.neuron_instance) | set(g.instances), key=lambda p: (p.count("."), p))
        children: dict[str, list[str]] = {}
        for p in paths:
            if not p:
                continue
            parent = p.rsplit(".", 1)[0] if "." in p else ""
            children.setdefault(parent, []).append(p)

        def emit(path: str, depth: int) -> None:
            pad = "  " * (depth + 1)
            if path:
                tmpl = g.instances[path].template if path in g.instances else ""
                lines.append(
                    f"{pad}subgraph {_q('cluster_' + path)} {{ label={_q(path + ' : ' + tmpl)};"
                    " style=rounded; color=gray50;"
                )
            for i in tree.get(path, []):
                label = g.names[i].rsplit(".", 1)[-1]
                shape = "doublecircle" if nap[i] else "circle"
                lines.append(f"{pad}  {_q(g.names[i])} [label={_q(label)}, shape={shape}];")
            for c in children.get(path, []):
                emit(c, depth + 1)
            if path:
                lines.append(f"{pad}}}")

        emit("", 0)
    else:
        for i, n in enumerate(g.names):
            lines.append(f"  {_q(n)} [shape={'doublecircle' if nap[i] else 'circle'}];")
    for s in range(min(g.n_synapses, max_edges)):
        a, b = int(g.pre[s]), int(g.post[s])
        exc = g.syn["E_syn"][s] > E_r[b]
        head = "normal" if exc else "dot"
        label = f"{g.syn['g_max'][s]:.3g} µS"
        lines.append(
            f"  {_q(g.names[a])} -> {_q(g.names[b])} [arrowhead={head}, label={_q(label)}, "
            f"color={'black' if exc else 'firebrick'}];"
        )
    lines.append("}")
    return "\n".join(lines) + "\n"


def draw(g: NetworkGraph, out: str | Path, view: str = "authoring", flag: str = "--out") -> str:
    """Write the drawing to ``out`` (.dot, .svg or .png); returns the method used."""
    out = Path(out)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in ("dot", "svg", "png", "pdf"):
        raise SNSError.at(Loc("--out"), f"unknown drawing format '.{fmt}'", ".dot, .svg, .png or .pdf")
    fileio.check_output(out, flag)
    dot = to_dot(g, view)
    if fmt == "dot":
        fileio.atomic_write_text(out, dot, flag)
        return "dot"
    exe = shutil.which("dot")
    if exe and g.n_neurons <= 5000:
        res = subprocess.run([exe, f"-T{fmt}"], input=dot.encode(), capture_output=True)
        if res.returncode == 0 and res.stdout:
            fileio.atomic_write_bytes(out, res.stdout, flag)
            return "graphviz"
    _draw_matplotlib(g, out, view, flag)
    return "matplotlib"


def _layers(members: list[int], pre: np.ndarray, post: np.ndarray) -> dict[int, int]:
    """Depth of each member along synapses inside its group (breadth-first from the group's
    entry neurons: those with no synapse from another member); cycles are cut at first visit."""
    mset = set(members)
    inside = [(int(a), int(b)) for a, b in zip(pre, post) if int(a) in mset and int(b) in mset and a != b]
    succ: dict[int, list[int]] = {m: [] for m in members}
    has_in = set()
    for a, b in inside:
        succ[a].append(b)
        has_in.add(b)
    depth: dict[int, int] = {}
    frontier = [m for m in members if m not in has_in] or members[:1]
    for m in frontier:
        depth[m] = 0
    while frontier:
        nxt = []
        for a in frontier:
            for b in succ[a]:
                if b not in depth:
                    depth[b] = depth[a] + 1
                    nxt.append(b)
        frontier = nxt
    for m in members:  # unreachable inside the group (fed only by cycles)
        depth.setdefault(m, 0)
    return depth


def _draw_matplotlib(g: NetworkGraph, out: Path, view: str, flag: str = "--out") -> None:
    """Layered drawing: one box per instance, neurons in columns by depth along the synapses."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch

    n = g.n_neurons
    pos = np.zeros((n, 2))
    groups: dict[str, list[int]] = {}
    for i, inst in enumerate(g.neuron_instance):
        groups.setdefault(inst if view == "authoring" else "", []).append(i)
    keys = sorted(groups)
    boxes: dict[str, tuple[float, float, float, float]] = {}
    x0, y0, row_h, max_w = 0.0, 0.0, 0.0, 0.0
    limit_w = 14.0
    for key in keys:
        members = groups[key]
        depth = _layers(members, g.pre, g.post)
        cols: dict[int, list[int]] = {}
        for m in members:
            cols.setdefault(depth[m], []).append(m)
        w = 1.4 * max(len(cols) - 1, 0) + 1.6
        h = 1.0 * max(len(c) for c in cols.values()) + 0.8
        if x0 > 0 and x0 + w > limit_w:
            x0, y0 = 0.0, y0 - row_h - 1.0
            row_h = 0.0
        for d, col in sorted(cols.items()):
            for j, m in enumerate(col):
                pos[m] = (x0 + 0.8 + 1.4 * d, y0 - 0.7 - 1.0 * j - 0.5 * (d % 2) * (len(col) > 1))
        boxes[key] = (x0, y0 - h - 0.3, w, h + 0.3)
        x0 += w + 0.8
        row_h = max(row_h, h)
        max_w = max(max_w, x0)
    total_h = -(y0 - row_h - 1.0)
    fig, ax = plt.subplots(figsize=(min(28.0, 1.0 + 0.75 * max_w), min(28.0, 1.5 + 0.75 * total_h)))
    if view == "authoring":
        for key, (bx, by, bw, bh) in boxes.items():
            if not key:
                continue
            ax.add_patch(
                FancyBboxPatch((bx, by), bw, bh, boxstyle="round,pad=0.05", fc="none", ec="gray", lw=0.8)
            )
            tmpl = g.instances[key].template if key in g.instances else ""
            ax.text(
                bx + 0.1,
                by + bh + 0.05,
                f"{key} : {tmpl}",
                ha="left",
                va="bottom",
                fontsize=7,
                color="dimgray",
            )
    E_r = g.neurons["E_r"]
    for s in range(min(g.n_synapses, 20000)):
        a, b = int(g.pre[s]), int(g.post[s])
        exc = g.syn["E_syn"][s] > E_r[b]
        ax.annotate(
            "",
            xy=pos[b],
            xytext=pos[a],
            arrowprops={
                "arrowstyle": "-|>" if exc else "-[",
                "color": "k" if exc else "firebrick",
                "lw": 0.6,
                "shrinkA": 7,
                "shrinkB": 7,
                "connectionstyle": "arc3,rad=0.12",
            },
        )
    ax.scatter(
        pos[:, 0], pos[:, 1], s=170, c=np.where(g.has_nap, "gold", "lightsteelblue"), edgecolors="k", zorder=3
    )
    if n <= 400:
        for i in range(n):
            ax.text(
                pos[i, 0], pos[i, 1] - 0.3, g.names[i].rsplit(".", 1)[-1], ha="center", va="top", fontsize=6.5
            )
    ax.set_aspect("equal")
    ax.axis("off")
    ax.margins(0.05)
    ax.set_title(
        f"{n} neurons, {g.n_synapses} synapses ({view} view)\n"
        "arrow = excitatory, bar = inhibitory or shunting (red), gold = persistent sodium",
        fontsize=8,
    )
    fig.tight_layout()
    try:
        fileio.save_figure(fig, out, flag)
    finally:
        plt.close(fig)
