"""Sweep specifications: ``--param NAME=SPEC`` parsed into axes, and axes combined into variants.

SPEC is one of::

    a,b,c                 a list of values ("0.1 mV,0.2 mV" or "0.1,0.2,0.5")
    lo:hi:linN            N values evenly spaced from lo to hi (both included)
    lo:hi:logN            N values spaced evenly in log from lo to hi (lo, hi > 0)
    lo:hi:stepX           lo, lo+X, ... up to hi (included when it falls on the grid)
    lo:hi  |  lo:hi:log   bounds only, for a seeded sample (--sample random:N or sobol:N)

Endpoints may carry units ("0.01:1 mV:log20"; a plain endpoint takes the other's unit). Values
are kept in canonical units (mV, nA, µS, nF, ms). Axes are combined as a grid (every
combination) or zipped (equal lengths, taken together); the sampled bounds are one joint axis
(scipy.stats.qmc, seeded). Errors point at ``--param:1:COL`` (the column in NAME=SPEC).
"""

from __future__ import annotations

import itertools
import json
import math
import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import Loc, SNSError
from ..units import UnitError, canonical_unit, parse_quantity

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_\[\]]*)*$")  # NAME or INSTANCE.path.NAME
_COUNT = re.compile(r"(lin|log)(\d+)$")
#: most variants one sweep may define
MAX_VARIANTS = 10_000_000


@dataclass
class Axis:
    """One swept parameter: its values (canonical units) or, for sampling, its bounds."""

    name: str
    values: list[float] = field(default_factory=list)
    unit: str = ""  # canonical unit of the values ('' for dimensionless)
    bounds: tuple[float, float] | None = None  # set for a sampled axis
    log: bool = False  # sampled in log space
    text: str = ""  # the spec as given


def _decimal(v: float) -> float:
    """``v`` rounded to 15 significant digits: a grid value lo + j·X (or linspace's) carries
    the roundoff of its sum in the 16th-17th digit (0.2799 + 2·5e-5 = 0.27999999999999997);
    rounded, it is the number its decimal spelling names (0.28), as a user who writes the grid
    expects, and the same as a value given in a list. 15 digits is the most that every double
    keeps through decimal and back."""
    return float(f"{float(v):.15g}")


def _err(col: int, message: str, expected: str, flag: str = "--param") -> SNSError:
    return SNSError.at(Loc(flag, 1, col), message, expected)


def _quantity(text: str, col: int, flag: str) -> tuple[float, tuple[int, ...] | None, bool]:
    """(canonical value, dimension, had a unit) of one endpoint or list item."""
    body = text.strip()
    if not body:
        raise _err(col, "empty value", "a number or a quantity such as '0.1 mV'", flag)
    try:
        q = parse_quantity(body)
    except UnitError as exc:
        lead = len(text) - len(text.lstrip())
        raise _err(
            col + lead + exc.offset,
            f"{body!r}: {exc.message}",
            "a number or a quantity such as '0.1 mV'",
            flag,
        ) from None
    has_unit = bool(re.search(r"[A-Za-zµ%]", re.sub(r"[eE][-+]?\d", "", body)))
    return q.value, (tuple(q.dim) if has_unit else None), has_unit


def _unify(
    items: list[tuple[float, tuple[int, ...] | None, bool]], cols: list[int], flag: str
) -> tuple[list[float], tuple[int, ...] | None]:
    """One dimension for all values; plain numbers take the unit of the others."""
    dims = {d for _, d, u in items if u}
    if len(dims) > 1:
        first = next(d for _, d, u in items if u)
        k = next(i for i, (_, d, u) in enumerate(items) if u and d != first)
        raise _err(
            cols[k], "values of one parameter have different dimensions", "one unit for all values", flag
        )
    dim = dims.pop() if dims else None
    return [v for v, _, _ in items], dim


def parse_param(item: str, flag: str = "--param") -> Axis:
    """``NAME=SPEC`` -> :class:`Axis`; SNSError at ``--param:1:COL`` on a bad spec."""
    if "=" not in item:
        raise _err(1, f"'{item}' is not NAME=SPEC", "e.g. --param delta=0.01:1:log20", flag)
    name, spec = item.split("=", 1)
    if not _NAME.match(name.strip()):
        raise _err(1, f"'{name}' is not a parameter name", "a name such as delta or hc.tau_h_max", flag)
    name = name.strip()
    base = len(name) + 2  # 1-based column of the spec's first character
    if not spec.strip():
        raise _err(base, f"no values for '{name}'", "a list a,b,c or a range lo:hi:linN|logN|stepX", flag)
    if ":" not in spec:
        parts, cols, col = spec.split(","), [], base
        for p in parts:
            cols.append(col)
            col += len(p) + 1
        items = [_quantity(p, c, flag) for p, c in zip(parts, cols, strict=True)]
        values, dim = _unify(items, cols, flag)
        return Axis(name, values, canonical_unit(dim) if dim else "", text=spec)
    parts = spec.split(":")
    if len(parts) > 3:
        col = base + len(":".join(parts[:3])) + 1
        raise _err(col - 1, f"'{spec}' has {len(parts)} ':'-separated parts", "lo:hi:linN|logN|stepX", flag)
    cols = [base, base + len(parts[0]) + 1]
    ends = [_quantity(parts[0], cols[0], flag), _quantity(parts[1], cols[1], flag)]
    kind = parts[2].strip() if len(parts) == 3 else ""
    kcol = base + len(parts[0]) + len(parts[1]) + 2
    step_item = None
    if kind.startswith("step"):
        step_item = _quantity(kind[4:], kcol + 4, flag)
        ends_all = [*ends, step_item]
        (lo, hi, step), dim = _unify(ends_all, [*cols, kcol + 4], flag)
    else:
        (lo, hi), dim = _unify(ends, cols, flag)
    unit = canonical_unit(dim) if dim else ""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise _err(base, "a bound is not finite", "finite bounds", flag)
    if kind in ("", "log"):
        if kind == "log" and not (lo > 0 and hi > 0):
            raise _err(base, f"log bounds {lo:g}:{hi:g} are not both positive", "lo > 0 and hi > 0", flag)
        if not hi > lo:
            raise _err(cols[1], f"upper bound {hi:g} is not above the lower bound {lo:g}", "lo < hi", flag)
        return Axis(name, [], unit, (lo, hi), kind == "log", spec)
    m = _COUNT.match(kind)
    if m:
        n = int(m.group(2))
        if n < 1 or n > MAX_VARIANTS:
            raise _err(kcol + 3, f"{n} points", f"between 1 and {MAX_VARIANTS:,} points", flag)
        if m.group(1) == "log":
            if not (lo > 0 and hi > 0):
                raise _err(
                    base, f"a log range needs positive ends, found {lo:g}:{hi:g}", "lo > 0 and hi > 0", flag
                )
            values = np.geomspace(lo, hi, n) if n > 1 else np.array([lo])
        else:
            values = np.linspace(lo, hi, n) if n > 1 else np.array([lo])
        values[0] = lo
        values[-1] = hi if n > 1 else lo
        if m.group(1) != "log":
            values = [_decimal(v) for v in values]
        return Axis(name, [float(v) for v in values], unit, text=spec)
    if step_item is not None:
        if not (step > 0 and math.isfinite(step)):
            raise _err(kcol + 4, f"step {step:g} is not positive", "a step X > 0", flag)
        if hi < lo:
            raise _err(
                cols[1], f"upper end {hi:g} is below the lower end {lo:g}", "lo <= hi for a step range", flag
            )
        n = int(math.floor((hi - lo) / step * (1 + 1e-12) + 1e-9)) + 1
        if n > MAX_VARIANTS:
            raise _err(kcol + 4, f"{n:,} points", f"at most {MAX_VARIANTS:,} points", flag)
        return Axis(name, [_decimal(lo + j * step) for j in range(n)], unit, text=spec)
    raise _err(kcol, f"unknown range kind '{kind}'", "linN, logN or stepX (e.g. lin10, log20, step0.5)", flag)


def parse_sample(text: str | None, flag: str = "--sample") -> tuple[str, int] | None:
    """``random:N`` or ``sobol:N`` -> (method, N); None when not given."""
    if text is None:
        return None
    m = re.fullmatch(r"\s*(random|sobol):(\d+)\s*", text)
    if not m:
        raise _err(1, f"'{text}' is not a sample", "random:N or sobol:N", flag)
    n = int(m.group(2))
    if not 1 <= n <= MAX_VARIANTS:
        raise _err(len(m.group(1)) + 2, f"{n} samples", f"between 1 and {MAX_VARIANTS:,}", flag)
    return m.group(1), n


def _sample(axes: list[Axis], method: str, n: int, seed: int) -> list[dict[str, float]]:
    from scipy.stats import qmc

    d = len(axes)
    if method == "sobol":
        u = qmc.Sobol(d, scramble=True, seed=seed).random(n)
    else:
        u = np.random.default_rng(seed).random((n, d))
    out = []
    for row in u:
        v = {}
        for x, a in zip(row, axes, strict=True):
            lo, hi = a.bounds  # type: ignore[misc]
            v[a.name] = float(
                math.exp(math.log(lo) + x * (math.log(hi) - math.log(lo))) if a.log else lo + x * (hi - lo)
            )
        out.append(v)
    return out


def combine(
    axes: list[Axis], mode: str = "grid", sample: tuple[str, int] | None = None, seed: int = 0
) -> list[dict[str, float]]:
    """The variants (name -> canonical value) of ``axes``, in a fixed order.

    ``grid``: every combination, the last axis fastest. ``zip``: the i-th value of every axis.
    Axes with bounds only are sampled jointly (``sample``) and form one axis of the combination.
    """
    names = [a.name for a in axes]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise _err(1, f"parameter '{sorted(dup)[0]}' is swept twice", "each --param name once")
    sampled = [a for a in axes if a.bounds is not None]
    listed = [a for a in axes if a.bounds is None]
    if sampled and sample is None:
        raise _err(
            1,
            f"'{sampled[0].name}={sampled[0].text}' gives bounds but no values",
            "a third part linN|logN|stepX, or --sample random:N|sobol:N",
        )
    if sample is not None and not sampled:
        raise SNSError.at(
            Loc("--sample", 1, 1),
            "--sample has no bounds to draw from",
            "at least one --param NAME=lo:hi (or lo:hi:log)",
        )
    blocks: list[list[dict[str, float]]] = [[{a.name: v} for v in a.values] for a in listed]
    if sampled:
        blocks.append(_sample(sampled, sample[0], sample[1], seed))  # type: ignore[index]
    if not blocks:
        return [{}]
    if mode == "zip":
        lengths = {len(b) for b in blocks}
        if len(lengths) > 1:
            desc = ", ".join(f"{a.name}: {len(a.values)}" for a in listed)
            raise SNSError.at(
                Loc("--combine", 1, 1),
                f"--combine zip needs axes of equal length ({desc})",
                "the same number of values for every --param, or --combine grid",
            )
        rows = [dict(kv for part in parts for kv in part.items()) for parts in zip(*blocks, strict=True)]
    elif mode == "grid":
        total = math.prod(len(b) for b in blocks)
        if total > MAX_VARIANTS:
            raise SNSError.at(
                Loc("--param", 1, 1), f"the grid has {total:,} variants", f"at most {MAX_VARIANTS:,}"
            )
        rows = [dict(kv for part in parts for kv in part.items()) for parts in itertools.product(*blocks)]
    else:
        raise SNSError.at(Loc("--combine", 1, 1), f"unknown combination '{mode}'", "grid or zip")
    return [{n: r[n] for n in names} for r in rows]


def variant_key(values: dict[str, float]) -> str:
    """A stable text key of one variant's values (exact: repr of each float), for --resume."""
    return json.dumps({k: repr(float(v)) for k, v in sorted(values.items())}, separators=(",", ":"))


def value_text(value: float, unit: str) -> str:
    """A value for the elaborator: the exact float with its canonical unit."""
    return f"{float(value)!r} {unit}".strip()
