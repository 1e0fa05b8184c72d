"""Step-response metrics and the objective of eq. (8).

For one step of the reference from r_prev to r (commanded), starting at t0 and scored over a
window of length W, the response is normalised as z(t) = (θ(t) − r_prev)/(r − r_prev):

* rise time: time from z first reaching 0.1 to z first reaching 0.9 (10-90 %). If z never
  reaches 0.9 in the window, rise = W·(1 + (0.9 − max z)) (continuous penalty, > W);
* overshoot: max(0, max z − 1)·100, in % of the step size;
* settling time: from t0 until z stays inside the 2 % band |z − 1| ≤ 0.02 for the rest of the
  window. If z is outside the band at the end of the window, settling = W·(1 + min(1, |z_end − 1|)).

eq. (8), summed over the steps:

    f = Σ (overshoot − 0)² + (1000·(rise − 0.02 s))² + (1000·(settling − 0.03 s))²

with overshoot in percent and times in seconds (so the factor 1000 makes 1 % ≈ 1 ms).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DESIRED_OVERSHOOT = 0.0  # %
DESIRED_RISE = 0.02  # s
DESIRED_SETTLING = 0.03  # s
BAND = 0.02


@dataclass
class StepMetrics:
    """The response to one reference step: rise time (s), overshoot (% of the step) and settling
    time (s), as defined in the module docstring (penalised values above the window when the
    response never gets there)."""

    rise: float  # s
    overshoot: float  # %
    settling: float  # s

    def cost(self) -> float:
        """This step's term of eq. (8): (overshoot − 0)² + (1000·(rise − 0.02))² +
        (1000·(settling − 0.03))², with times in s (so 1 ms weighs as 1 % overshoot)."""
        return (
            (self.overshoot - DESIRED_OVERSHOOT) ** 2
            + (1000.0 * (self.rise - DESIRED_RISE)) ** 2
            + (1000.0 * (self.settling - DESIRED_SETTLING)) ** 2
        )


def _first_cross(t: np.ndarray, z: np.ndarray, level: float) -> float | None:
    idx = np.nonzero(z >= level)[0]
    if len(idx) == 0:
        return None
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    a, b = z[i - 1], z[i]
    frac = (level - a) / (b - a) if b != a else 0.0
    return float(t[i - 1] + frac * (t[i] - t[i - 1]))


def step_metrics(
    t: np.ndarray, y: np.ndarray, t0: float, r_prev: float, r: float, window: float
) -> StepMetrics:
    """Metrics of the response ``y(t)`` to a step r_prev → r at t0, over [t0, t0 + window)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    sel = (t >= t0 - 1e-12) & (t < t0 + window - 1e-12)
    ts = t[sel] - t0
    z = (y[sel] - r_prev) / (r - r_prev)
    t10 = _first_cross(ts, z, 0.1)
    t90 = _first_cross(ts, z, 0.9)
    if t10 is not None and t90 is not None:
        rise = t90 - t10
    else:
        rise = window * (1.0 + (0.9 - float(z.max())))
    overshoot = max(0.0, float(z.max()) - 1.0) * 100.0
    outside = np.nonzero(np.abs(z - 1.0) > BAND)[0]
    if len(outside) == 0:
        settling = 0.0
    elif outside[-1] == len(z) - 1:
        settling = window * (1.0 + min(1.0, abs(float(z[-1]) - 1.0)))
    else:
        i = int(outside[-1])
        settling = float(ts[i + 1])
    return StepMetrics(float(rise), float(overshoot), float(settling))


def eq8(metrics: list[StepMetrics]) -> float:
    """Eq. (8): the sum of :meth:`StepMetrics.cost` over the steps (dimensionless; 0 for an empty
    list)."""
    return float(sum(m.cost() for m in metrics))
