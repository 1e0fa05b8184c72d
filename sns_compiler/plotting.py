"""Plots of recorded runs (headless, Agg): one figure per recording (docs/recording.md).

Open loop: membrane potentials against time. Closed loop (a recording with a body's state):
four panels on one time axis: membrane potentials, joint angles, body pose (thorax height,
forward and lateral position, roll and pitch) and stance bars (a foot held by its stance
constraint).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .fileio import figure_format, save_figure
from .recording import Recording


def plot_recording(
    rec: Recording,
    out: str | Path,
    indices: Sequence[int] | None = None,
    max_traces: int = 24,
    title: str | None = None,
    flag: str = "output",
) -> int:
    """Draw ``rec`` to ``out`` (.png, .svg, .pdf); returns the number of neuron traces drawn.

    ``indices``: the recorded neurons to draw (e.g. from :func:`sns_compiler.names.select`);
    default the first ``max_traces``.
    """
    figure_format(out, flag)  # an unknown format fails before any drawing
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    idx = list(range(len(rec.names)) if indices is None else indices)[:max_traces]
    t = rec.t / 1000.0
    if rec.has_body:
        fig, axes = plt.subplots(4, 1, figsize=(11, 11), sharex=True,
                                 gridspec_kw={"height_ratios": [3, 3, 2.2, 1.6]})
        _traces(axes[0], rec, idx, t)
        _joints(axes[1], rec, t)
        _pose(axes[2], rec, t)
        _stance(axes[3], rec, t)
        axes[-1].set_xlabel("time (s)")
        top = axes[0]
    else:
        fig, top = plt.subplots(figsize=(10, 4 + 0.15 * len(idx)))
        _traces(top, rec, idx, t)
        top.set_xlabel("time (s)")
    if title:
        top.set_title(title)
    if not rec.complete:
        why = str(rec.meta.get("failure", "")) if "failure" in rec.meta else ""
        top.text(0.01, 0.98, "incomplete run" + (f": {why}" if why else ""), transform=top.transAxes,
                 va="top", color="firebrick", fontsize=8)
    fig.tight_layout()
    try:
        save_figure(fig, out, flag, dpi=110)
    finally:
        plt.close(fig)
    return len(idx)


def _traces(ax: Any, rec: Recording, idx: list[int], t: np.ndarray) -> None:
    for i in idx:
        ax.plot(t, rec.V[:, i], lw=1.0, label=rec.names[i])
    ax.set_ylabel("membrane potential (mV)")
    if idx:
        ax.legend(fontsize=7, loc="upper right", ncol=max(1, len(idx) // 12))
    elif rec.has_body:
        ax.text(0.5, 0.5, "no neuron traces recorded", transform=ax.transAxes, ha="center", color="0.4")
    ax.grid(alpha=0.3)


def _joints(ax: Any, rec: Recording, t: np.ndarray) -> None:
    q = np.asarray(rec.meta["q"])
    names = rec.labels("q")
    for j in range(q.shape[1]):
        ax.plot(t, np.degrees(q[:, j]), lw=0.8, label=names[j] if j < len(names) else str(j))
    ax.set_ylabel("joint angle (deg)")
    ax.legend(fontsize=6, loc="upper right", ncol=max(1, (q.shape[1] + 5) // 6))
    ax.grid(alpha=0.3)


def _pose(ax: Any, rec: Recording, t: np.ndarray) -> None:
    pos = np.asarray(rec.meta["base_pos"])
    for k, lab in enumerate(("x (forward)", "y (lateral)", "z (height)")):
        ax.plot(t, pos[:, k], lw=1.0, label=f"thorax {lab}")
    ax.set_ylabel("position (cm)")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    if "base_orn" in rec.meta:
        x, y, z, w = (np.asarray(rec.meta["base_orn"])[:, i] for i in range(4))
        roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
        ax2 = ax.twinx()
        ax2.plot(t, np.degrees(roll), "--", lw=0.8, color="C4", label="roll")
        ax2.plot(t, np.degrees(pitch), "--", lw=0.8, color="C5", label="pitch")
        ax2.set_ylabel("roll, pitch (deg)")
        ax2.legend(fontsize=7, loc="upper right")


def _stance(ax: Any, rec: Recording, t: np.ndarray) -> None:
    stuck = np.asarray(rec.meta["stuck"]).astype(bool)
    feet = rec.labels("stuck")
    end = t[-1] if len(t) else 0.0
    for row in range(stuck.shape[1]):
        s = stuck[:, row]
        edges = np.flatnonzero(np.diff(np.r_[False, s, False].astype(np.int8)))
        spans = []
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            stop = t[b] if b < len(t) else end
            spans.append((t[a], stop - t[a]))
        ax.broken_barh(spans, (row - 0.4, 0.8), color="C0")
    ax.set_yticks(range(stuck.shape[1]), feet[: stuck.shape[1]])
    ax.set_ylim(stuck.shape[1] - 0.5, -0.5)
    ax.set_ylabel("stance")
    ax.grid(alpha=0.3, axis="x")
