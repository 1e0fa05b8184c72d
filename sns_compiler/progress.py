"""Progress of long work (closed-loop runs, ``sns walk``, tuning) with an ETA, on stderr.

With the optional extra ``sns-compiler[progress]`` (tqdm) and a terminal, a tqdm bar; otherwise
plain lines at most every ``every_s`` seconds of wall time, each with the fraction done, the rate
and the ETA (estimated from the rate so far). Nothing is printed when ``enabled`` is False.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any, TextIO


def format_seconds(s: float) -> str:
    """``95`` → ``'1:35'``, ``3725`` → ``'1:02:05'``; ``'?'`` when unknown."""
    if not math.isfinite(s) or s < 0:
        return "?"
    s = int(round(s))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


class Progress:
    """Counts ``done`` of ``total`` units (e.g. simulated s, joints); :meth:`update` sets the
    count, :meth:`close` ends the display. Use as a context manager.

    Args:
        total: the amount of work, in ``unit``.
        label: what is being done, the start of every line (``"closed loop"``, ``"tune"``).
        unit: the unit of ``total`` and ``done`` as shown (``"s simulated"``, ``"joints"``).
        stream: where to write (default stderr).
        enabled: False shows nothing (the count is still kept).
        every_s: the least wall time (s) between two plain lines.
        fmt: the format of ``done`` and ``total`` in plain lines.
        bar: use a tqdm bar (when tqdm is installed); default: when ``stream`` is a terminal.
    """

    def __init__(
        self,
        total: float,
        label: str,
        unit: str = "",
        *,
        stream: TextIO | None = None,
        enabled: bool = True,
        every_s: float = 2.0,
        fmt: str = "{:.3f}",
        bar: bool | None = None,
    ):
        self.total = float(total)
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.every_s = every_s
        self.fmt = fmt
        self.done = 0.0
        self.t0 = time.perf_counter()
        self._last = -math.inf
        self._bar: Any = None
        use_bar = bar if bar is not None else _isatty(self.stream)
        if enabled and use_bar:
            try:
                from tqdm import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self._bar = tqdm(total=self.total, desc=label, unit=unit or "it", file=self.stream,
                                 leave=True, dynamic_ncols=True,
                                 bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} {unit} "
                                 "[{elapsed}<{remaining}]")

    def eta(self) -> float:
        """Seconds still needed at the rate so far (inf before any progress)."""
        el = time.perf_counter() - self.t0
        if self.done <= 0 or el <= 0:
            return math.inf
        return (self.total - self.done) * el / self.done

    def line(self, extra: str = "") -> str:
        """The plain-text progress line: label, done/total with the unit, the percentage, the
        elapsed time and the ETA (``m:ss`` or ``h:mm:ss``), then ``extra`` if given."""
        frac = self.done / self.total if self.total > 0 else 1.0
        u = f" {self.unit}" if self.unit else ""
        return (f"{self.label}: {self.fmt.format(self.done)}/{self.fmt.format(self.total)}{u} "
                f"({100 * frac:.0f} %), elapsed {format_seconds(time.perf_counter() - self.t0)}, "
                f"ETA {format_seconds(self.eta())}" + (f"; {extra}" if extra else ""))

    def update(self, done: float, extra: str = "") -> None:
        """Set the count to ``done`` (in the unit of ``total``); redraws the bar, or prints a
        line at most every ``every_s`` s of wall time and not once the work is done. ``extra``
        is appended to the line (or shown after the bar), e.g. a real-time factor."""
        if not self.enabled:
            self.done = done
            return
        if self._bar is not None:
            self._bar.update(done - self.done)
            if extra:
                self._bar.set_postfix_str(extra, refresh=False)
            self.done = done
            return
        self.done = done
        now = time.perf_counter()
        if now - self._last >= self.every_s and done < self.total:
            self._last = now
            print("  " + self.line(extra), file=self.stream, flush=True)

    def close(self) -> None:
        """End the bar (plain mode prints nothing more: the caller prints its summary)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False
