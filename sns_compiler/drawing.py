"""Draw a network: the authoring view (neurons clustered by instance) or the flat view.

DOT is written directly (no extra dependency); SVG/PNG/PDF use Graphviz's ``dot`` when it is on
the PATH (the system package ``graphviz``), otherwise a layout of our own drawn with matplotlib
(headless, Agg): nested boxes per instance, neurons in columns along the signal flow, weights on
the edges of small networks, labels on a white ground above the edges.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import Any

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


#: layout units (one neuron column is ``COL`` wide, one row ``ROW`` high)
COL, ROW, PAD, TITLE, GAP = 1.5, 1.0, 0.35, 0.45, 0.7


class _Node:
    """One instance (or the root) of the authoring view: its own neurons and child instances,
    laid out as a row of blocks inside a box."""

    def __init__(self, path: str):
        self.path = path
        self.own: list[int] = []
        self.children: list[_Node] = []
        self.w = self.h = 0.0
        self.rel: dict[int, tuple[float, float]] = {}  # neuron -> position relative to the box corner
        self.boxes: list[tuple[str, float, float, float, float]] = []  # (path, x, y, w, h) relative

    def neurons(self) -> list[int]:
        out = list(self.own)
        for c in self.children:
            out.extend(c.neurons())
        return out


def _tree(g: NetworkGraph, view: str) -> _Node:
    """The instance hierarchy with each neuron at its innermost instance (flat view: one node)."""
    root = _Node("")
    if view != "authoring":
        root.own = list(range(g.n_neurons))
        return root
    nodes = {"": root}
    paths = sorted(set(g.neuron_instance) | set(g.instances), key=lambda p: (p.count("."), p))

    def node(path: str) -> _Node:
        if path not in nodes:
            parent = node(path.rsplit(".", 1)[0] if "." in path else "")
            nodes[path] = _Node(path)
            parent.children.append(nodes[path])
        return nodes[path]

    for p in paths:
        node(p)
    for i, inst in enumerate(g.neuron_instance):
        node(inst).own.append(i)
    for nd in nodes.values():  # children in the order of their first neuron (declaration order)
        nd.children.sort(key=lambda c: min(c.neurons(), default=1 << 62))
    return root


def _layout(nd: _Node, g: NetworkGraph, top: bool, wrap: float) -> None:
    """Sizes and relative positions of ``nd`` and everything inside it (children first). Blocks
    (the own neurons, then each child box) go into columns by their depth along the signal flow
    between them (blocks of one depth stacked in one column, so that parallel blocks do not lie
    across each other's edges), columns left to right, wrapping into rows at ``wrap`` layout
    units at the top level."""
    for c in nd.children:
        _layout(c, g, False, wrap)
    items: list[tuple[float, float, Any, list[int]]] = []  # (w, h, payload, neurons)
    if nd.own:
        depth = _layers(nd.own, g.pre, g.post)
        cols: dict[int, list[int]] = {}
        for m in nd.own:
            cols.setdefault(depth[m], []).append(m)
        per_col = max(len(c) for c in cols.values())
        rel = {}
        for k, (_d, col) in enumerate(sorted(cols.items())):
            off = 0.5 * (per_col - len(col)) * ROW
            for j, m in enumerate(col):
                rel[m] = (k * COL + 0.5 * COL, -(off + j * ROW + 0.5 * ROW))
        items.append((len(cols) * COL, per_col * ROW, ("own", rel), list(nd.own)))
    for c in nd.children:
        items.append((c.w, c.h, ("child", c), c.neurons()))
    depth = _flow_depths([it[3] for it in items], g)
    columns: dict[int, list[tuple[float, float, Any]]] = {}
    for k in sorted(range(len(items)), key=lambda k: (depth[k], k)):
        columns.setdefault(depth[k], []).append(items[k][:3])
    # a column of blocks is one block of the row: its width the widest, its height the stack's
    # (a column taller than ``wrap`` at the top level is cut into several side by side)
    stacks = []
    for whole in (columns[d] for d in sorted(columns)):
        parts: list[list[tuple[float, float, Any]]] = [[]]
        height = 0.0
        for blk in whole:
            if top and parts[-1] and height + blk[1] > wrap:
                parts.append([])
                height = 0.0
            parts[-1].append(blk)
            height += blk[1] + GAP
        for col in parts:
            cw = max(w for w, _h, _p in col)
            ch = sum(h for _w, h, _p in col) + GAP * (len(col) - 1)
            stacks.append((cw, ch, col))
    rows: list[list[tuple[float, float, Any]]] = [[]]
    x = 0.0
    for cw, ch, col in stacks:
        if top and x > 0 and x + cw > wrap:
            rows.append([])
            x = 0.0
        rows[-1].append((cw, ch, col))
        x += cw + GAP
    placed: list[tuple[float, float, Any]] = []
    inner_w = inner_h = 0.0
    y = 0.0
    for row in rows:
        row_h = max((h for _w, h, _c in row), default=0.0)
        x = 0.0
        for cw, ch, col in row:  # a column centred vertically in its row, blocks centred in it
            yy = y - 0.5 * (row_h - ch)
            for w, h, payload in col:
                placed.append((x + 0.5 * (cw - w), yy, payload))
                yy -= h + GAP
            x += cw + GAP
        inner_w = max(inner_w, x - GAP)
        y -= row_h + GAP
        inner_h = -(y + GAP)
    pad = 0.0 if top else PAD
    head = 0.0 if top else TITLE
    for bx, by, (kind, obj) in placed:
        ox, oy = pad + bx, -(head + pad) + by
        if kind == "own":
            for m, (px, py) in obj.items():
                nd.rel[m] = (ox + px, oy + py)
        else:
            for m, (px, py) in obj.rel.items():
                nd.rel[m] = (ox + px, oy + py)
            nd.boxes.append((obj.path, ox, oy, obj.w, obj.h))
            nd.boxes.extend((p, ox + qx, oy + qy, qw, qh) for p, qx, qy, qw, qh in obj.boxes)
    nd.w = inner_w + 2 * pad
    nd.h = inner_h + 2 * pad + head


def _flow_order(groups: list[list[int]], g: NetworkGraph) -> list[int]:
    """Indices of ``groups`` (neuron lists) ordered by depth along the synapses between them
    (sources first, then the given order); cycles are cut at first visit."""
    depth = _flow_depths(groups, g)
    return sorted(range(len(groups)), key=lambda k: (depth[k], k))


def _flow_depths(groups: list[list[int]], g: NetworkGraph) -> dict[int, int]:
    """Depth of each of ``groups`` (neuron lists) along the synapses between them: 0 for groups
    fed by no other group, else one more than the group first found feeding it (breadth-first;
    cycles are cut at first visit)."""
    if len(groups) < 2:
        return {k: 0 for k in range(len(groups))}
    owner = {}
    for k, members in enumerate(groups):
        for m in members:
            owner[m] = k
    succ: dict[int, set[int]] = {k: set() for k in range(len(groups))}
    has_in: set[int] = set()
    for a, b in zip(g.pre, g.post):
        ka, kb = owner.get(int(a)), owner.get(int(b))
        if ka is not None and kb is not None and ka != kb:
            succ[ka].add(kb)
            has_in.add(kb)
    depth = {k: 0 for k in range(len(groups)) if k not in has_in} or {0: 0}
    frontier = sorted(depth)
    while frontier:
        nxt = []
        for a in frontier:
            for b in sorted(succ[a]):
                if b not in depth:
                    depth[b] = depth[a] + 1
                    nxt.append(b)
        frontier = nxt
    return {k: depth.get(k, 0) for k in range(len(groups))}


def _draw_matplotlib(g: NetworkGraph, out: Path, view: str, flag: str = "--out") -> None:
    """Nested boxes, one per instance (the template's name in its title), neurons in columns by
    depth along the synapses; weights on the edges of small networks; labels drawn over the
    edges on a white ground so that no edge hides them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyBboxPatch

    n = g.n_neurons
    root = _tree(g, view)
    _layout(root, g, True, wrap=max(18.0, 3.0 * np.sqrt(max(n, 1))))
    pos = np.zeros((n, 2))
    for m, xy in root.rel.items():
        pos[m] = xy
    width, height = max(root.w, 2.0), max(root.h, 1.0)
    scale = 0.85 if n <= 60 else 0.6
    scale = min(scale, 29.0 / width, 29.0 / height)  # inches per layout unit (figure at most 30 in)
    fig, ax = plt.subplots(figsize=(min(30.0, max(6.5, 1.0 + scale * width)),
                                    min(30.0, max(3.0, 1.0 + scale * height))))
    for path, bx, by, bw, bh in root.boxes:
        depth = path.count(".")
        ax.add_patch(FancyBboxPatch((bx, by - bh), bw, bh, boxstyle="round,pad=0.02,rounding_size=0.15",
                                    fc=(0.5, 0.55, 0.7, 0.06 + 0.04 * depth), ec="0.45", lw=0.8, zorder=0))
        tmpl = g.instances[path].template if path in g.instances else ""
        title = f"{path.rsplit('.', 1)[-1]} : {tmpl}"
        fit = max(4, int(bw * scale * 72 / (0.6 * 7.5)))  # characters of 7.5 pt across the box
        if len(title) > fit:
            title = title[: fit - 1] + "…"
        ax.text(bx + 0.12, by - 0.06, title, ha="left", va="top",
                fontsize=7.5, color="0.25", zorder=5, clip_on=False,
                bbox={"fc": "white", "ec": "none", "alpha": 0.7, "pad": 0.5})
    E_r = g.neurons["E_r"]
    shown = min(g.n_synapses, 20000)
    weights = shown <= 150
    for s in range(shown):
        a, b = int(g.pre[s]), int(g.post[s])
        exc = g.syn["E_syn"][s] > E_r[b]
        color = "0.15" if exc else "firebrick"
        if a == b:
            continue
        dist = float(np.hypot(*(pos[b] - pos[a])))
        rad = 0.18 * min(1.0, 3.0 / max(dist, 1e-9))  # long edges flatter: they stay in the picture
        ax.annotate("", xy=pos[b], xytext=pos[a], zorder=1,
                    arrowprops={"arrowstyle": "-|>" if exc else "-[", "color": color, "lw": 0.7,
                                "shrinkA": 8, "shrinkB": 8, "connectionstyle": f"arc3,rad={rad}"})
        if weights:
            # on the arc (matplotlib's arc3: control point at the chord's middle + rad·(dy, −dx)),
            # 70 % of the way to the target: crossing edges and opposite pairs keep apart labels
            (x1, y1), (x2, y2) = pos[a], pos[b]
            cx, cy = 0.5 * (x1 + x2) + rad * (y2 - y1), 0.5 * (y1 + y2) - rad * (x2 - x1)
            t = 0.7
            mx = (1 - t) ** 2 * x1 + 2 * t * (1 - t) * cx + t * t * x2
            my = (1 - t) ** 2 * y1 + 2 * t * (1 - t) * cy + t * t * y2
            ax.text(mx, my, f"{g.syn['g_max'][s]:.3g}", fontsize=5.5, color=color, ha="center",
                    va="center", zorder=2, bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 0.3})
    ax.scatter(pos[:, 0], pos[:, 1], s=150, c=np.where(g.has_nap, "gold", "lightsteelblue"), edgecolors="k",
               linewidths=0.8, zorder=3)
    if n <= 400:
        for i in range(n):
            name = g.names[i]
            inst = g.neuron_instance[i] if view == "authoring" else ""
            label = name[len(inst) + 1:] if inst and name.startswith(inst + ".") else name
            ax.text(pos[i, 0], pos[i, 1] - 0.24, label, ha="center", va="top", fontsize=6.5, zorder=4,
                    bbox={"fc": "white", "ec": "none", "alpha": 0.85, "pad": 0.4})
    ax.set_xlim(-0.4, width + 0.4)
    ax.set_ylim(-height - 0.5, 0.4)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(f"{n} neurons, {g.n_synapses} synapses ({view} view)", fontsize=9)
    key = [
        Line2D([], [], color="0.15", marker=">", lw=0.8, label="excitatory"),
        Line2D([], [], color="firebrick", marker="|", lw=0.8, label="inhibitory or shunting"),
        Line2D([], [], ls="", marker="o", mfc="gold", mec="k", label="persistent sodium"),
    ]
    note = "numbers: g_max (µS)" if weights else f"{shown} of {g.n_synapses} synapses drawn" if shown < \
        g.n_synapses else "g_max not shown (> 150 synapses)"
    key.append(Line2D([], [], ls="", label=note))
    ax.legend(handles=key, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=4, fontsize=7, frameon=False)
    try:
        fileio.save_figure(fig, out, flag, bbox_inches="tight", pad_inches=0.15, dpi=130)
    finally:
        plt.close(fig)
