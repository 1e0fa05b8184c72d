"""Plot a measure of a sweep against its swept parameters (headless, Agg).

One parameter: the measure against it. Two or more: against the first, one line per value of the
second (further parameters: one panel per combination, up to 12). Failed variants and NaN
measures (e.g. no oscillation) are left out of the lines and marked along the x axis.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..fileio import figure_format, save_figure


def plot_sweep(
    rows: list[dict[str, Any]],
    params: list[str],
    measure: str,
    out: str | Path,
    units: dict[str, str] | None = None,
    log_axes: set[str] | None = None,
    title: str = "",
    flag: str = "--plot",
    measure_unit: str = "",
) -> int:
    """Write the figure to ``out``; returns the number of points drawn."""
    figure_format(out, flag)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    units = units or {}
    log_axes = log_axes or set()
    x_name = params[0] if params else "variant"
    line_name = params[1] if len(params) > 1 else None
    rest = params[2:]
    panels: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        panels.setdefault(tuple(r.get(p) for p in rest), []).append(r)
    keys = sorted(panels)[:12]
    ncols = min(3, len(keys))
    nrows = math.ceil(len(keys) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.4 * ncols, 4.2 * nrows), squeeze=False)
    drawn = 0
    for ax, key in zip(axes.flat, keys, strict=False):
        sub = panels[key]
        lines: dict[Any, list[dict[str, Any]]] = {}
        for r in sub:
            lines.setdefault(r.get(line_name) if line_name else None, []).append(r)
        cmap = plt.get_cmap("viridis")
        for j, lv in enumerate(sorted(lines, key=lambda v: (v is None, v))):
            pts = sorted(lines[lv], key=lambda r: r.get(x_name, r["variant"]))
            x = np.array([r.get(x_name, r["variant"]) for r in pts], dtype=float)
            y = np.array(
                [r.get(measure, math.nan) if r["status"] == "ok" else math.nan for r in pts], dtype=float
            )
            color = cmap(j / max(len(lines) - 1, 1))
            label = (
                None if line_name is None else f"{line_name} = {lv:.4g} {units.get(line_name, '')}".rstrip()
            )
            ax.plot(x, y, "o-", ms=3.5, lw=1.2, color=color, label=label)
            bad = ~np.isfinite(y)
            if bad.any():
                ax.plot(
                    x[bad], np.zeros(bad.sum()), "x", color=color, ms=5, transform=ax.get_xaxis_transform()
                )
            drawn += int((~bad).sum())
        if x_name in log_axes:
            ax.set_xscale("log")
        ax.set_xlabel(f"{x_name} ({units[x_name]})" if units.get(x_name) else x_name)
        ax.set_ylabel(f"{measure} ({measure_unit})" if measure_unit else measure)
        ax.grid(True, alpha=0.3)
        if rest:
            ax.set_title(", ".join(f"{p} = {v:.4g}" for p, v in zip(rest, key, strict=True)), fontsize=9)
        if line_name:
            ax.legend(fontsize=7, ncol=2 if len(lines) > 6 else 1)
    for ax in list(axes.flat)[len(keys) :]:
        ax.set_visible(False)
    fig.suptitle(title + ("\n× on the axis: failed or no value" if drawn < len(rows) else ""), fontsize=10)
    fig.tight_layout()
    save_figure(fig, out, flag, dpi=110)
    plt.close(fig)
    return drawn
