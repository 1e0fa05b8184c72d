"""Plots of recorded runs (headless, Agg)."""

from __future__ import annotations

import fnmatch
from pathlib import Path

from .fileio import figure_format, save_figure
from .simulator import Recording


def plot_recording(
    rec: Recording,
    out: str | Path,
    patterns: list[str] | None = None,
    max_traces: int = 24,
    title: str | None = None,
    flag: str = "output",
) -> int:
    """Membrane potential traces (mV) against time (s); returns the number of traces drawn."""
    figure_format(out, flag)  # an unknown format fails before any drawing
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    idx = [
        i for i, n in enumerate(rec.names) if not patterns or any(fnmatch.fnmatchcase(n, p) for p in patterns)
    ][:max_traces]
    fig, ax = plt.subplots(figsize=(10, 4 + 0.15 * len(idx)))
    t = rec.t / 1000.0
    for i in idx:
        ax.plot(t, rec.V[:, i], lw=1.0, label=rec.names[i])
    ax.set_xlabel("time (s)")
    ax.set_ylabel("membrane potential (mV)")
    if title:
        ax.set_title(title)
    if idx:
        ax.legend(fontsize=7, loc="upper right", ncol=max(1, len(idx) // 12))
    ax.grid(alpha=0.3)
    if not rec.complete:
        ax.text(0.01, 0.98, "incomplete run", transform=ax.transAxes, va="top", color="firebrick")
    fig.tight_layout()
    try:
        save_figure(fig, out, flag, dpi=110)
    finally:
        plt.close(fig)
    return len(idx)
