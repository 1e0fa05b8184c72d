"""Per-joint optimisation of eq. (8) over (G_syn,P, G_syn,I, T_max,ext, T_max,flx).

Optimizer: a global look then local refinement, in normalised log-parameter space
u ∈ [0, 1]⁴ (u = 0 / 1 at the lower / upper bound of log p): the start point and 2^m ≈ budget/6
points of a scrambled Sobol sequence (scipy.stats.qmc, fixed seed 0), then scipy
``minimize(method="Nelder-Mead")`` (bounded: the simplex is clipped to the box) from the start
point and from the best two Sobol points, the rest of the budget split between the three.
Why Nelder-Mead: eq. (8) is built from threshold-crossing times and is piecewise smooth with
small jumps (a crossing moves by one step), so finite-difference gradients (the paper's
fmincon) are unreliable; Nelder-Mead needs no gradient, is deterministic (fixed initial
simplex; the Sobol points are seeded: same inputs, same parameters), and 4 parameters are its
sweet spot.
The optimised objective is eq. (8) plus an acceptance guard 1e4·Σ max(0, overshoot − 4 %)²,
zero whenever every step overshoots less than 4 %; without it eq. (8) trades overshoot
(1 % ≈ 1 ms) for settling time. Reported costs are pure eq. (8). The budget is the total
number of objective evaluations.

Bounds (around the start values): G_syn,P and G_syn,I in [0.005, 20] µS (start 0.1 µS, the
library's transmission(k = 1) for k_P; G_syn,I starts at the same value), T_max in
[0.25, 40] × the start value T_max·r = k_j·1 rad (bodies/simroach2 rule), capped at T_MAX_CAP =
2 N (about 80 × SimRoach2's weight): without a cap the optimiser trades P gain for tens of
newtons of T_max that no insect muscle has (an earlier walking model of this body used
0.12–1.67 N).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from .metrics import StepMetrics, eq8
from .rig import JointSpec, Rig1DOF

G_BOUNDS = (0.005, 20.0)  # µS
T_FACTOR = (0.25, 40.0)
T_MAX_CAP = 2.0e5  # dyn (2 N), a physiological ceiling per muscle
OS_LIMIT = 4.0  # %: acceptance guard (every joint's overshoot must stay under 5 %)
OS_PENALTY = 1.0e4
G_P0 = 0.1
SEED = 0
N_LOCAL = 3
G_I0 = 0.1


@dataclass
class TuneResult:
    """The outcome of :func:`tune_joint` for one joint.

    ``start`` and ``best`` are parameter dicts as :func:`as_dict` makes them (G_P, G_I in µS;
    T_ext, T_flx in dyn), ``cost_*`` their eq. (8) values (without the overshoot guard) and
    ``metrics_*`` their step metrics in the 1-DOF rig; ``n_eval`` counts rig runs and ``seconds``
    is the wall time of the tuning (s).
    """

    joint: str
    start: dict
    best: dict
    cost_start: float
    cost_best: float
    metrics_start: list[StepMetrics]
    metrics_best: list[StepMetrics]
    n_eval: int
    seconds: float


def _bounds(spec: JointSpec) -> np.ndarray:
    T_f, T_e = spec.T_max0
    lo = [G_BOUNDS[0], G_BOUNDS[0], T_e * T_FACTOR[0], T_f * T_FACTOR[0]]
    hi = [G_BOUNDS[1], G_BOUNDS[1], min(T_e * T_FACTOR[1], T_MAX_CAP), min(T_f * T_FACTOR[1], T_MAX_CAP)]
    return np.log(np.array([lo, hi]))


def start_params(spec: JointSpec) -> np.ndarray:
    """The start point (G_P µS, G_I µS, T_ext dyn, T_flx dyn): 0.1 µS for both gains and the
    rule's T_max of the joint's extensor and flexor (``spec.T_max0`` is (flexor, extensor))."""
    return np.array([G_P0, G_I0, spec.T_max0[1], spec.T_max0[0]])


def to_u(p: np.ndarray, lb: np.ndarray) -> np.ndarray:
    """Parameters ``p`` (> 0) in the normalised log space: 0 at the lower and 1 at the upper
    bound, where ``lb`` is the (2, 4) array of log lower and log upper bounds. Not clipped."""
    return (np.log(p) - lb[0]) / (lb[1] - lb[0])


def from_u(u: np.ndarray, lb: np.ndarray) -> np.ndarray:
    """The inverse of :func:`to_u`, with ``u`` clipped to [0, 1] first (so the result is always
    inside the bounds)."""
    return np.exp(lb[0] + np.clip(u, 0.0, 1.0) * (lb[1] - lb[0]))


def as_dict(p: np.ndarray) -> dict:
    """A parameter vector as ``{"G_P": µS, "G_I": µS, "T_ext": dyn, "T_flx": dyn}``."""
    return {"G_P": float(p[0]), "G_I": float(p[1]), "T_ext": float(p[2]), "T_flx": float(p[3])}


def tune_joint(spec: JointSpec, budget: int = 400, rig: Rig1DOF | None = None, lib=None) -> TuneResult:
    """Minimise eq. (8) (plus the overshoot guard) for one joint in the 1-DOF rig.

    The search is the one in the module docstring: the start point and a seeded Sobol set, then
    Nelder-Mead from the three best points; deterministic for the same inputs.

    Args:
        spec: the joint, as :func:`sns_compiler.design.specs.joint_specs` builds it.
        budget: the number of objective evaluations (rig runs) to spend, about.
        rig: a rig to reuse; by default a new :class:`.rig.Rig1DOF` of ``spec``.
        lib: the library directory of the PI template, passed to the rig (default: the
            project's library).

    Returns:
        A :class:`TuneResult` with the start and the best parameters found.
    """
    t_start = time.perf_counter()
    rig = rig or Rig1DOF(spec, lib)
    lb = _bounds(spec)
    cache: dict[tuple, float] = {}
    n_eval = [0]

    def cost_of(p):
        _, q, _, _ = rig.run(*p)
        m = rig.metrics(q)
        return eq8(m), m

    def penalised(p):
        c, m = cost_of(p)
        return c + OS_PENALTY * sum(max(0.0, x.overshoot - OS_LIMIT) ** 2 for x in m)

    def fun(u):
        key = tuple(np.round(np.clip(u, 0, 1), 12))
        if key in cache:
            return cache[key]
        n_eval[0] += 1
        c = penalised(from_u(np.asarray(u), lb))
        cache[key] = c
        return c

    p0 = start_params(spec)
    c0, m0 = cost_of(p0)
    u0 = to_u(p0, lb)
    # 1. global look: the start point and a scrambled Sobol set (fixed seed: deterministic)
    m = max(2, int(math.log2(max(4, budget // 6))))
    pts = np.vstack([np.clip(u0, 0, 1), qmc.Sobol(4, scramble=True, seed=SEED).random_base2(m)])
    vals = np.array([fun(u) for u in pts])
    # 2. local: Nelder-Mead from the start point and the best Sobol points with the rest of the budget
    order = [0] + [int(i) + 1 for i in np.argsort(vals[1:], kind="stable")]
    i_best = int(np.argmin(vals))
    best_u, best_c = pts[i_best], float(vals[i_best])
    left = budget - len(pts)
    for rank in range(N_LOCAL):
        evals = left // (N_LOCAL - rank)
        if evals < 6:
            break
        u_s = pts[order[rank]]
        simplex = np.vstack(
            [u_s] + [u_s + 0.1 * np.eye(4)[i] * (1 if u_s[i] < 0.85 else -1) for i in range(4)]
        )
        opts = {"initial_simplex": np.clip(simplex, 0, 1), "maxfev": evals, "xatol": 1e-4, "fatol": 1e-3}
        before = n_eval[0]
        res = minimize(
            fun,
            u_s,
            method="Nelder-Mead",
            bounds=[(0.0, 1.0)] * 4,
            options=opts,
        )
        left -= n_eval[0] - before
        if res.fun < best_c:
            best_u, best_c = np.clip(res.x, 0, 1), float(res.fun)
    pb = from_u(best_u, lb)
    cb, mb = cost_of(pb)
    return TuneResult(
        spec.name,
        as_dict(p0),
        as_dict(pb),
        float(c0),
        float(cb),
        m0,
        mb,
        n_eval[0] + 2,
        time.perf_counter() - t_start,
    )


def summary(m: list[StepMetrics]) -> dict:
    """The worst step: ``rise_max`` and ``settling_max`` (s), ``overshoot_max`` (%).

    Raises ValueError on an empty list.
    """
    return {
        "rise_max": max(x.rise for x in m),
        "overshoot_max": max(x.overshoot for x in m),
        "settling_max": max(x.settling for x in m),
    }


__all__ = ["tune_joint", "TuneResult", "math"]


def cost_1dof(spec: JointSpec, params: dict, lib=None) -> list[StepMetrics]:
    """Step metrics of ``params`` in the 1-DOF rig."""
    rig = Rig1DOF(spec, lib)
    _, q, _, _ = rig.run(params["G_P"], params["G_I"], params["T_ext"], params["T_flx"])
    return rig.metrics(q)
