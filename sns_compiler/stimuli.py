"""Stimuli: time courses of input-channel currents (nA), from YAML or the command line.

Kinds: constant, step, pulse (optionally repeating with ``period``), ramp, sine and csv. Each
stimulus is a dict in canonical units (times in ms, currents in nA); the value during the step
that starts at time t is the stimulus evaluated at t.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from .errors import Loc, SNSError
from .units import DIMENSIONS, Quantity, UnitError, parse_quantity

KINDS = ("constant", "step", "pulse", "ramp", "sine", "csv")
#: keys each kind of stimulus needs (a sine also needs frequency or period)
REQUIRED_KEYS = {
    "constant": ("value",),
    "step": ("value", "start"),
    "pulse": ("value", "start", "width"),
    "ramp": ("slope",),
    "sine": ("amplitude",),
    "csv": ("file",),
}
KEY_DIMS = {
    "start": "time",
    "stop": "time",
    "width": "time",
    "period": "time",
    "frequency": "rate",
    "phase": "dimensionless",
}


AMOUNT_EXPECTED = "a number (times the input scale) or a current such as '2 nA'"
SLOPE_EXPECTED = "a slope such as '0.01 nA/ms' (a current per time) or '0.5 /s' (a rate, times the scale)"
_CURRENT_RATE = (0, 1, -1, 0, 0)


def to_current(q: Quantity, key: str, scale: float) -> float:
    """A stimulus amount in nA: a current as given, a plain number times the channel scale.

    For ``slope``: a current per time as given, a rate times the scale (nA/ms).

    Args:
        q: the parsed amount.
        key: the stimulus key it is for (``value``, ``amplitude``, ``offset`` or ``slope``).
        scale: the input channel's scale (nA per unit of a plain number).

    Raises:
        UnitError: ``q`` has another dimension.
    """
    if key == "slope":
        if tuple(q.dim) == _CURRENT_RATE:
            return q.value
        if tuple(q.dim) == DIMENSIONS["rate"]:
            return q.value * scale
        raise UnitError(f"'slope' must be a current per time or a rate, found {q}")
    if q.dim == DIMENSIONS["current"]:
        return q.value
    if q.is_dimensionless:
        return q.value * scale
    raise UnitError(f"'{key}' must be a number or a current, found {q}")


def stimulus_problem(st: dict[str, Any]) -> tuple[str, str, str] | None:
    """(key, message, expected) for a value no time course can have, else None: a period ≤ 0
    (a sine divides by it), a negative width, an infinite start, stop, frequency or phase."""
    period = st.get("period")
    if isinstance(period, int | float) and not period > 0:
        return "period", f"'period' must be > 0, found {period:g} ms", "a positive time such as '500 ms'"
    width = st.get("width")
    if isinstance(width, int | float) and not width >= 0:
        return "width", f"'width' must be ≥ 0, found {width:g} ms", "a non-negative time"
    for key in ("start", "stop", "frequency", "phase", "value", "amplitude", "offset", "slope"):
        v = st.get(key)
        if isinstance(v, float) and not math.isfinite(v):
            return key, f"'{key}' is not finite", "a finite value"
    return None


def _window(t: np.ndarray, st: dict[str, Any], default_start: float = 0.0) -> np.ndarray:
    start = st.get("start", default_start)
    stop = st.get("stop", math.inf)
    return (t >= start) & (t < stop)


def evaluate_stimulus(st: dict[str, Any], t: np.ndarray, cache: dict[str, Any] | None = None) -> np.ndarray:
    """Current (nA) of one stimulus at times ``t`` (ms).

    ``st`` is a stimulus dict in canonical units (times and periods in ms, frequency in 1/ms,
    phase in rad, amounts in nA, slope in nA/ms), as the loader or :func:`parse_cli_stimulus`
    makes it; outside its ``start``..``stop`` window the current is 0 (a csv stimulus has no
    window). A sine is
    offset + amplitude·sin(2π·f·(t − start) + phase); a csv stimulus is interpolated linearly
    and held at its first and last value outside its times. ``cache`` (a dict kept by the
    caller) avoids reading a CSV file again. Raises SNSError if a CSV file cannot be read.
    """
    kind = st["kind"]
    out = np.zeros_like(t, dtype=np.float64)
    if kind == "constant":
        out[_window(t, st)] = st["value"]
    elif kind == "step":
        out[_window(t, st)] = st["value"]
    elif kind == "pulse":
        start, width = st["start"], st["width"]
        period = st.get("period")
        rel = t - start
        if period:
            rel = np.where(rel >= 0, np.mod(rel, period), rel)
        on = (rel >= 0) & (rel < width) & (t < st.get("stop", math.inf))
        out[on] = st["value"]
    elif kind == "ramp":
        start = st.get("start", 0.0)
        w = _window(t, st)
        out[w] = st.get("offset", 0.0) + st["slope"] * (t[w] - start)
    elif kind == "sine":
        start = st.get("start", 0.0)
        freq = st["frequency"] if "frequency" in st else 1.0 / st["period"]
        w = _window(t, st)
        out[w] = st.get("offset", 0.0) + st["amplitude"] * np.sin(
            2 * math.pi * freq * (t[w] - start) + st.get("phase", 0.0)
        )
    elif kind == "csv":
        tt, vv = load_csv(st, cache)
        out = np.interp(t, tt, vv, left=vv[0], right=vv[-1]) * st.get("scale", 1.0)
    return out


def load_csv(st: dict[str, Any], cache: dict[str, Any] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Read a stimulus CSV: a header row, a time column ('t_ms' or 't_s'), a value column.

    The time column is the first named ``t_ms``, ``time_ms``, ``t`` (all ms), ``t_s`` or
    ``time_s`` (s); the value column is ``st["column"]``, or the first other column. Blank rows
    are skipped.

    Returns:
        (times in ms, values as written in the file), both float arrays.

    Raises:
        SNSError: the file cannot be read, is not CSV, has no data rows, no time column or no
            such value column, a non-numeric cell, or times that decrease (at its row).
    """
    key = f"{st['file']}::{st.get('column')}"
    if cache is not None and key in cache:
        return cache[key]
    where = Loc(str(st.get("loc", st["file"])))
    path = Path(st["file"])
    from . import fileio

    text = fileio.read_input_text(path, where, "stimulus file", str(path))
    try:
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as exc:
        raise SNSError.at(Loc(str(path), 1, 1), f"stimulus file is not CSV ({exc})", "a CSV file") from None
    if len(rows) < 2:
        raise SNSError.at(Loc(str(path), 1, 1), "stimulus CSV has no data rows", "a header and ≥ 1 rows")
    header = [h.strip() for h in rows[0]]
    tcol = next((i for i, h in enumerate(header) if h in ("t_ms", "time_ms", "t", "t_s", "time_s")), None)
    if tcol is None:
        raise SNSError.at(
            Loc(str(path), 1, 1),
            "no time column in the header row",
            "a column named t_ms, time_ms, t, t_s or time_s",
        )
    tscale = 1000.0 if header[tcol] in ("t_s", "time_s") else 1.0
    col = st.get("column")
    if col is None:
        vcol = next((i for i in range(len(header)) if i != tcol), None)
    else:
        vcol = header.index(col) if col in header else None
    if vcol is None:
        raise SNSError.at(
            Loc(str(path), 1, 1), f"no value column '{col}' in the header row", "the name of a column"
        )
    tt, vv = [], []
    for r, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        try:
            tt.append(float(row[tcol]) * tscale)
            vv.append(float(row[vcol]))
        except (ValueError, IndexError):
            raise SNSError.at(
                Loc(str(path), r, 1), f"row {r} is not numeric", "numbers in every column"
            ) from None
    t_arr, v_arr = np.asarray(tt), np.asarray(vv)
    if np.any(np.diff(t_arr) < 0):
        raise SNSError.at(Loc(str(path), 2, tcol + 1), "times are not increasing", "sorted times")
    if cache is not None:
        cache[key] = (t_arr, v_arr)
    return t_arr, v_arr


def channel_currents(
    stimuli: list[dict[str, Any]], channels: list[str], t: np.ndarray, cache: dict[str, Any] | None = None
) -> np.ndarray:
    """Summed current (nA) per channel at times ``t`` (ms): array of shape (len(t), len(channels)).

    Every stimulus adds to the column of its ``input``; raises ValueError if that is not one of
    ``channels`` (the loader has checked it for stimuli from a file).
    """
    out = np.zeros((len(t), len(channels)))
    for st in stimuli:
        c = channels.index(st["input"])
        out[:, c] += evaluate_stimulus(st, t, cache)
    return out


def parse_cli_stimulus(text: str, channels: list[str], scales: list[float]) -> dict[str, Any]:
    """A stimulus dict from ``sns run --stim INPUT:KIND[:key=value,...]``.

    E.g. ``drive:step:value=2nA,start=1s``. Times, frequency and phase are parsed with their
    units; amounts are currents, or plain numbers times the channel's scale
    (:func:`to_current`).

    Args:
        text: the option's value.
        channels: the network's input channel names.
        scales: each channel's scale (nA per unit of a plain number), in the order of
            ``channels``.

    Returns:
        The stimulus dict in canonical units (ms, 1/ms, rad, nA, nA/ms), as
        :func:`evaluate_stimulus` takes it.

    Raises:
        SNSError: at ``--stim`` and the column of the problem: an unknown input, kind or key, a
            value of the wrong dimension, a missing required key or an impossible value
            (:func:`stimulus_problem`).
    """
    where = Loc("--stim", 1, 1)
    parts = text.split(":", 2)
    if len(parts) < 2:
        raise SNSError.at(
            where,
            f"stimulus '{text}' is not INPUT:KIND[:key=value,...]",
            "e.g. drive:step:value=2nA,start=100ms",
        )
    name, kind = parts[0].strip(), parts[1].strip()
    if name not in channels:
        from .errors import did_you_mean

        raise SNSError.at(
            where,
            f"unknown input '{name}'{did_you_mean(name, channels)}",
            "one of: " + (", ".join(channels) or "(the network declares no inputs)"),
        )
    if kind not in KINDS:
        raise SNSError.at(
            Loc("--stim", 1, len(name) + 2), f"unknown stimulus kind '{kind}'", "one of " + ", ".join(KINDS)
        )
    scale = scales[channels.index(name)]
    st: dict[str, Any] = {"input": name, "kind": kind}
    col = len(name) + len(kind) + 3
    if len(parts) == 3 and parts[2].strip():
        for item in parts[2].split(","):
            if "=" not in item:
                raise SNSError.at(Loc("--stim", 1, col), f"'{item}' is not key=value", "key=value")
            key, val = (s.strip() for s in item.split("=", 1))
            try:
                if key in KEY_DIMS:
                    st[key] = parse_quantity(val, KEY_DIMS[key]).value
                elif key in ("value", "amplitude", "offset", "slope"):
                    st[key] = to_current(parse_quantity(val), key, scale)
                elif key == "file":
                    st["file"] = val
                elif key == "column":
                    st["column"] = val
                else:
                    raise UnitError(f"unknown stimulus key '{key}'")
            except UnitError as exc:
                if key in ("value", "amplitude", "offset"):
                    expected = AMOUNT_EXPECTED
                elif key == "slope":
                    expected = SLOPE_EXPECTED
                elif key in KEY_DIMS:
                    expected = f"a {KEY_DIMS[key]}"
                else:
                    expected = (
                        "keys value, start, stop, width, period, slope, amplitude, frequency, offset, phase"
                    )
                raise SNSError.at(Loc("--stim", 1, col), str(exc), expected) from None
            col += len(item) + 1
    needed = REQUIRED_KEYS[kind]
    missing = [k for k in needed if k not in st]
    if kind == "sine" and "frequency" not in st and "period" not in st:
        missing.append("frequency")
    if missing:
        raise SNSError.at(where, f"a {kind} stimulus needs {', '.join(missing)}", f"{kind} with {needed}")
    problem = stimulus_problem(st)
    if problem:
        raise SNSError.at(where, f"stimulus '{text}': {problem[1]}", problem[2])
    return st
