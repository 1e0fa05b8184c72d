"""Draw a network: the authoring view (neurons clustered by instance) or the flat view.

DOT is written directly (no extra dependency); SVG/PNG use graphviz's ``dot`` when it is on the
PATH, otherwise networkx positions drawn with matplotlib (headless, Agg).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np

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


def draw(g: NetworkGraph, out: str | Path, view: str = "authoring") -> str:
    """Write the drawing to ``out`` (.dot, .svg or .png); returns the method used."""
    out = Path(out)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in ("dot", "svg", "png", "pdf"):
        raise SNSError.at(Loc("--out"), f"unknown drawing format '.{fmt}'", ".dot, .svg, .png or .pdf")
    dot = to_dot(g, view)
    out.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "dot":
        out.write_text(dot)
        return "dot"
    exe = shutil.which("dot")
    if exe and g.n_neurons <= 5000:
        subprocess.run([exe, f"-T{fmt}", "-o", str(out)], input=dot.encode(), check=True)
        return "graphviz"
    _draw_matplotlib(g, out, view)
    return "matplotlib"


def _draw_matplotlib(g: NetworkGraph, out: Path, view: str) -> None:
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
    cols = int(np.ceil(np.sqrt(len(keys))))
    for k, key in enumerate(keys):
        members = groups[key]
        cx, cy = (k % cols) * 3.0, -(k // cols) * 3.0
        m = len(members)
        radius = 0.9 if m > 1 else 0.0
        for j, i in enumerate(members):
            ang = 2 * np.pi * j / max(m, 1)
            pos[i] = (cx + radius * np.cos(ang), cy + radius * np.sin(ang))
    size = max(6.0, min(30.0, 2.0 + 1.6 * cols))
    fig, ax = plt.subplots(figsize=(size, size * 0.8))
    if view == "authoring":
        for k, key in enumerate(keys):
            if not key:
                continue
            cx, cy = (k % cols) * 3.0, -(k // cols) * 3.0
            ax.add_patch(
                FancyBboxPatch(
                    (cx - 1.3, cy - 1.3), 2.6, 2.6, boxstyle="round,pad=0.05", fc="none", ec="gray", lw=0.8
                )
            )
            tmpl = g.instances[key].template if key in g.instances else ""
            ax.text(cx, cy + 1.4, f"{key} : {tmpl}", ha="center", fontsize=7, color="gray")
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
                "shrinkA": 6,
                "shrinkB": 6,
                "connectionstyle": "arc3,rad=0.15",
            },
        )
    ax.scatter(
        pos[:, 0], pos[:, 1], s=160, c=np.where(g.has_nap, "gold", "lightsteelblue"), edgecolors="k", zorder=3
    )
    if n <= 400:
        for i in range(n):
            ax.text(pos[i, 0], pos[i, 1] - 0.28, g.names[i].rsplit(".", 1)[-1], ha="center", fontsize=6)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(f"{n} neurons, {g.n_synapses} synapses ({view} view); gold = NaP; red = inhibitory")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
