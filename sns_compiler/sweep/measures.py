"""Named measures of one variant's run: ``--measure NAME[(args)]``, ``LABEL=NAME(args)``,
``module:function(args)``.

Open-loop measures take a :class:`sns_compiler.testing.Result` (traces by neuron name, relative
to rest); every public measuring method of it is available by name (``period``, ``steady``,
``value_at``, ``slope``, ``peak``, ``bounds``, ``phase``, ``rising``...), plus ``frequency``
(Hz), ``amplitude`` (mV), ``rise_time`` (ms) and ``final`` (mV). Closed-loop measures take a
:class:`Walk` (the body recording): ``speed`` (cm/s), ``tripod_phase`` (cycles off the ideal
tripod), ``distance``/``lateral_drift`` (cm), ``duty``, ``step_frequency`` (Hz), ``leg_phase``.
Arguments are comma separated; a plain number is in canonical units (mV, ms, nA), a string may
carry units (``2 s``), ``between=1s..4s`` gives a window. A user function gets the same object
first and returns a number or a dict of numbers (columns ``LABEL.key``).
"""

from __future__ import annotations

import importlib
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import Loc, SNSError

OPEN_LOOP_EXTRA = ("frequency", "amplitude", "rise_time", "final")
RESULT_METHODS = ("period", "steady", "value_at", "slope", "peak", "bounds", "phase", "rising")
CLOSED_LOOP = ("speed", "tripod_phase", "distance", "lateral_drift", "duty", "step_frequency", "leg_phase")
#: units of the built-in measures (for plot labels and docs)
UNITS = {
    "period": "ms", "frequency": "Hz", "steady": "mV", "value_at": "mV", "slope": "mV/ms", "peak": "mV",
    "bounds": "mV", "phase": "cycles", "rising": "crossings", "rise_time": "ms", "amplitude": "mV",
    "final": "mV", "speed": "cm/s", "tripod_phase": "cycles", "distance": "cm", "lateral_drift": "cm",
    "duty": "", "step_frequency": "Hz", "leg_phase": "cycles",
}  # fmt: skip
_CALL = re.compile(
    r"^\s*(?:([A-Za-z_][\w.]*)\s*=\s*)?([A-Za-z_][\w.]*(?::[A-Za-z_]\w*)?)\s*(?:\((.*)\))?\s*$"
)


@dataclass
class Measure:
    """One parsed ``--measure``: its column label, the function and its arguments."""

    label: str
    name: str
    args: list[Any] = field(default_factory=list)
    kwargs: dict[str, Any] = field(default_factory=dict)
    closed_loop: bool | None = None  # None: a user function (either kind)
    text: str = ""


def _arg(text: str) -> Any:
    text = text.strip()
    if ".." in text:
        a, b = text.split("..", 1)
        return (_arg(a) if a.strip() else None, _arg(b) if b.strip() else None)
    try:
        return float(text)
    except ValueError:
        return text


def parse_measure(text: str, flag: str = "--measure") -> Measure:
    """Parse ``[LABEL=]NAME[(a, b, key=value)]``; SNSError at ``--measure:1:COL`` if malformed."""
    m = _CALL.match(text)
    if not m:
        col = text.find("(") + 1 if "(" in text and not text.rstrip().endswith(")") else 1
        raise SNSError.at(
            Loc(flag, 1, max(col, 1)),
            f"'{text}' is not a measure",
            "NAME(args), LABEL=NAME(args) or module:function(args), e.g. period(hc.left)",
        )
    label, name, inner = m.group(1), m.group(2), m.group(3)
    args: list[Any] = []
    kwargs: dict[str, Any] = {}
    if inner and inner.strip():
        for part in inner.split(","):
            if "=" in part:
                k, v = part.split("=", 1)
                kwargs[k.strip()] = _arg(v)
            else:
                args.append(_arg(part))
    if ":" in name:
        closed = None
    elif name in RESULT_METHODS or name in OPEN_LOOP_EXTRA:
        closed = False
    elif name in CLOSED_LOOP:
        closed = True
    else:
        from ..errors import did_you_mean

        col = text.find(name) + 1
        raise SNSError.at(
            Loc(flag, 1, col),
            f"unknown measure '{name}'{did_you_mean(name, RESULT_METHODS + OPEN_LOOP_EXTRA + CLOSED_LOOP)}",
            "one of " + ", ".join(RESULT_METHODS + OPEN_LOOP_EXTRA + CLOSED_LOOP) + ", or module:function",
        )
    return Measure(label or text.strip(), name, args, kwargs, closed, text)


def resolve_user(m: Measure, flag: str = "--measure") -> Callable[..., Any]:
    """Import ``module:function`` (SNSError if it cannot be found)."""
    mod, _, fn = m.name.partition(":")
    try:
        obj = getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError) as exc:
        raise SNSError.at(
            Loc(flag, 1, 1),
            f"measure '{m.name}': {exc}",
            "an importable module:function (the current directory is on the path)",
        ) from None
    if not callable(obj):
        raise SNSError.at(Loc(flag, 1, 1), f"measure '{m.name}' is not callable", "a function")
    return obj


# ---------------------------------------------------------------------------- open loop
def rise_time(res: Any, name: str, lo: Any = "10 %", hi: Any = "90 %", between: Any = None) -> float:
    """Time (ms) from crossing ``lo`` to crossing ``hi`` of the way from the first sample to the
    steady value (mean of the last 10 %); works for falling responses too. NaN if not reached."""
    from ..testing import _window

    w = _window(res.t, between)
    t = res.t[w]
    x = res.u(name)[w]
    x0 = float(x[0])
    x1 = float(np.mean(x[-max(1, len(x) // 10) :]))
    span = x1 - x0
    if span == 0 or len(x) < 2:
        return math.nan
    f = (x - x0) / span

    def frac(v: Any) -> float:
        if isinstance(v, str) and v.strip().endswith("%"):
            return float(v.strip()[:-1]) / 100.0
        return float(v)

    def first(level: float) -> float:
        k = np.flatnonzero(f >= level)
        if not len(k):
            return math.nan
        j = int(k[0])
        if j == 0:
            return float(t[0])
        a, b = f[j - 1], f[j]
        return float(t[j - 1] + (level - a) / (b - a) * (t[j] - t[j - 1]))

    return first(frac(hi)) - first(frac(lo))


def _open_loop(res: Any, m: Measure) -> Any:
    if m.name == "frequency":
        p = res.period(*m.args, **m.kwargs)
        return 1000.0 / p if math.isfinite(p) and p > 0 else math.nan
    if m.name == "amplitude":
        lo, hi = res.bounds(*m.args, **m.kwargs)
        return hi - lo
    if m.name == "rise_time":
        return rise_time(res, *m.args, **m.kwargs)
    if m.name == "final":
        return float(res.u(*m.args)[-1])
    if m.name == "rising":
        return len(res.rising(*m.args, **m.kwargs))
    if m.name == "peak":
        return res.peak(*m.args, **m.kwargs)[0]
    out = getattr(res, m.name)(*m.args, **m.kwargs)
    return out


def result_of(net: Any, rec: Any) -> Any:
    """A :class:`sns_compiler.testing.Result` over a :class:`Recording` of ``net``."""
    from ..testing import Harness, Result

    h = Harness(graph=None, net=net, dt=float(rec.t[1] - rec.t[0]) if len(rec.t) > 1 else 0.1)  # type: ignore[arg-type]
    E_r = rec.meta.get("E_r")
    if E_r is None:
        E_r = net.E_r[[net.neuron_index(n) for n in rec.names]]
    return Result(h, rec.t, rec.names, rec.V, np.asarray(E_r), {})


# ---------------------------------------------------------------------------- closed loop
@dataclass
class Walk:
    """A closed-loop recording (``data`` as saved by ``sns run --body``; ``t`` in s) and its feet."""

    data: dict[str, np.ndarray]
    feet: list[str]

    def summary(self, t0: Any = 1.0, t1: Any = None) -> Any:
        """Gait measures (sns_compiler.body.gait.summarize) over [t0, t1] s; strings may carry units."""
        from ..body.gait import summarize

        def sec(x: Any) -> float | None:
            if x is None:
                return None
            if isinstance(x, str):
                from ..units import parse_quantity

                return parse_quantity(x, "time").value / 1000.0
            return float(x)

        return summarize(self.data, self.feet, sec(t0) or 0.0, sec(t1))


def _closed_loop(walk: Walk, m: Measure) -> Any:
    kw = dict(m.kwargs)
    window = {k: kw.pop(k) for k in ("t0", "t1") if k in kw}
    s = walk.summary(**window)
    foot = str(m.args[0]) if m.args else None
    if m.name == "speed":
        return s.speed
    if m.name == "tripod_phase":
        return s.tripod_error
    if m.name == "distance":
        return s.distance
    if m.name == "lateral_drift":
        return s.lateral_drift
    table = {"duty": s.duty, "step_frequency": s.frequency, "leg_phase": s.phase}[m.name]
    if foot is None:
        return dict(table)
    if foot not in table:
        raise KeyError(f"no foot '{foot}' (feet: {', '.join(table)})")
    return table[foot]


def evaluate(measures: list[Measure], subject: Any, closed_loop: bool) -> dict[str, float]:
    """Columns (label -> float) of every measure on one run's ``subject`` (Result or Walk).

    A tuple result becomes ``label[0]``, ``label[1]``...; a dict ``label.key``. Errors propagate
    (the runner marks the row failed with the message)."""
    cols: dict[str, float] = {}
    for m in measures:
        if m.closed_loop is None:
            val = resolve_user(m)(subject, *m.args, **m.kwargs)
        elif closed_loop:
            val = _closed_loop(subject, m)
        else:
            val = _open_loop(subject, m)
        if isinstance(val, dict):
            for k, v in val.items():
                cols[f"{m.label}.{k}"] = float(v)
        elif isinstance(val, tuple | list | np.ndarray):
            for k, v in enumerate(val):
                cols[f"{m.label}[{k}]"] = float(v)
        else:
            cols[m.label] = float(val)
    return cols
