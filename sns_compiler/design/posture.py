"""Rest posture (paper §2.5.1, eqs. 6-7).

Per leg, with x_i = (θ_i − θ_i^lb)/(θ_i^ub − θ_i^lb) (eq. 6):

    minimise  f(x) = (4/n)·xᵀ(x − 1)           (eq. 7; f = −1 at x = ½, every joint centred)
    s.t.      g(x) = h_des,  0 ≤ x ≤ 1

The paper prints eq. (7) with a leading minus sign, but states that f = −1 at x = ½ and that the
posture keeps joints away from their limits; with the minus sign f would be +1 at the centre and
minimising it would drive every joint to a limit. The sign is therefore taken as a typo and
f = (4/n)·xᵀ(x − 1) ∈ [−1, 0] is used (its minimum −1 is exactly the centred posture).

g is the vertical distance from the body frame (thorax centre) down to the foot's ground
contact point (tarsus centre minus its radius), by the URDF's forward kinematics in the body
frame with the body level. Solver: scipy ``minimize(method="SLSQP")`` — it is the scipy method
made for smooth problems with equality constraints and simple bounds, uses the analytic
gradients given here (∇f and ∇g from the manipulator Jacobian), is deterministic and converges
in a handful of iterations for n = 5; ``trust-constr`` would also work but is 10-50× slower for
nothing gained here. Deterministic multi-start (x0 = ½, 0.35, 0.65 for every joint) guards
against a local minimum of the non-convex constraint; the best feasible result wins.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..body.urdf_model import URDFModel


@dataclass
class LegPosture:
    """The rest posture of one leg: its joints from the body outwards with their limits
    ``lower``, ``upper`` and rest angles ``theta`` (rad), the normalised angles ``x`` (eq. 6),
    the objective ``f`` (eq. 7) and the height ``g`` reached (cm), and how SLSQP ended
    (``success`` also requires g = h_des within 1e-8 cm)."""

    leg: str
    foot: str
    joints: list[str]
    lower: np.ndarray
    upper: np.ndarray
    x: np.ndarray
    theta: np.ndarray
    f: float
    g: float
    success: bool
    nit: int
    message: str


def f_obj(x: np.ndarray) -> float:
    """Eq. (7)."""
    n = len(x)
    return float(4.0 / n * x @ (x - 1.0))


def leg_joints(model: URDFModel, foot: str) -> list[str]:
    """The revolute and continuous joints on the chain from the base to link ``foot``, base first."""
    return [j.name for j in model.chain(foot) if j.type in ("revolute", "continuous")]


def solve_leg(
    model: URDFModel,
    foot: str,
    h_des: float,
    foot_radius: float = 0.0,
    q_other: dict[str, float] | None = None,
    leg: str = "",
) -> LegPosture:
    """Solve eqs. (6)-(7) for the chain from the base to link ``foot``.

    Args:
        model: the body's kinematic model (lengths in cm).
        foot: the leg's tarsus link.
        h_des: the height to reach: body frame above the foot's ground contact (cm).
        foot_radius: radius of the foot's contact sphere (cm), subtracted from the tarsus centre.
        q_other: angles (rad) of joints outside the chain (default 0).
        leg: the leg's name in the result (default ``foot``).

    Returns:
        The best of the three starts; ``success`` is False when none reaches ``h_des``.
    """
    names = leg_joints(model, foot)
    lb = np.array([model.joints[n].lower for n in names])
    ub = np.array([model.joints[n].upper for n in names])
    span = ub - lb
    base_q = dict(q_other or {})

    def qmap(x):
        d = dict(base_q)
        d.update({n: float(t) for n, t in zip(names, lb + span * x, strict=True)})
        return d

    def g(x):
        return float(-model.point(foot, (0.0, 0.0, 0.0), qmap(x))[2] + foot_radius)

    def g_grad(x):
        jn, J = model.jacobian(foot, (0.0, 0.0, 0.0), qmap(x))
        col = {n: i for i, n in enumerate(jn)}
        return np.array([-J[2, col[n]] for n in names]) * span

    n = len(names)

    def f_grad(x):
        return 4.0 / n * (2.0 * x - 1.0)

    best = None
    for start in (0.5, 0.35, 0.65):
        x0 = np.full(n, start)
        res = minimize(
            f_obj,
            x0,
            jac=f_grad,
            method="SLSQP",
            bounds=[(0.0, 1.0)] * n,
            constraints=[{"type": "eq", "fun": lambda x: g(x) - h_des, "jac": g_grad}],
            options={"ftol": 1e-12, "maxiter": 200},
        )
        x = np.clip(res.x, 0.0, 1.0)
        feas = abs(g(x) - h_des) < 1e-8
        cand = (not feas, f_obj(x), x, res)
        if best is None or cand[:2] < best[:2]:
            best = cand
    assert best is not None
    _, fx, x, res = best
    feasible = abs(g(x) - h_des) < 1e-8
    # SLSQP's own flag is not enough: started at the optimum with a constraint residual of
    # roundoff size (1.6e-11 cm for SimRoach2's front legs), scipy >= 1.16 runs into its iteration
    # limit without moving. A feasible point that meets the first-order (KKT) conditions is the
    # solution whatever the flag says.
    kkt = kkt_residual(f_grad(x), g_grad(x), x)
    optimal = bool(res.success) or kkt < KKT_TOL
    message = str(res.message)
    if optimal and not res.success:
        message += f"; KKT residual {kkt:.1e}: optimal"
    return LegPosture(
        leg or foot,
        foot,
        names,
        lb,
        ub,
        x,
        lb + span * x,
        fx,
        g(x),
        feasible and optimal,
        int(res.nit),
        message,
    )


#: largest first-order residual |∇f − λ∇g| over the free variables taken as optimal (x units)
KKT_TOL = 1e-8


def kkt_residual(df: np.ndarray, dg: np.ndarray, x: np.ndarray, bound_tol: float = 1e-9) -> float:
    """First-order optimality residual of min f subject to g = h and 0 ≤ x ≤ 1 at ``x``.

    Variables at a bound whose gradient of f points out of the box are held by the bound and
    left out; over the others, λ is the least-squares multiplier of ∇f = λ∇g and the residual is
    the largest component of ∇f − λ∇g (0 at a KKT point). ``df``, ``dg``: the gradients of f and g.
    """
    at_lo = (x <= bound_tol) & (df > 0)
    at_hi = (x >= 1.0 - bound_tol) & (df < 0)
    free = ~(at_lo | at_hi)
    if not free.any():
        return 0.0
    a, b = df[free], dg[free]
    gg = float(b @ b)
    lam = float(a @ b) / gg if gg > 0 else 0.0
    return float(np.abs(a - lam * b).max())


def nearest_limit(postures: list[LegPosture]) -> tuple[str, float, str]:
    """(joint, distance in x units, 'lower'|'upper') of the joint nearest one of its limits."""
    best = ("", 2.0, "")
    for p in postures:
        for n, x in zip(p.joints, p.x, strict=True):
            d, side = (x, "lower") if x < 1 - x else (1 - x, "upper")
            if d < best[1]:
                best = (n, float(d), side)
    return best


def plot_sliders(postures: list[LegPosture], path) -> None:
    """Figure 7c: x of every joint on a slider between 0 and 1."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n_legs = len(postures)
    fig, axes = plt.subplots(1, n_legs, figsize=(2.3 * n_legs, 3.2), sharey=False)
    axes = np.atleast_1d(axes)
    for ax, p in zip(axes, postures, strict=True):
        y = np.arange(len(p.joints))[::-1]
        ax.hlines(y, 0, 1, color="0.75", lw=4)
        ax.plot(p.x, y, "o", color="C3", ms=8)
        ax.axvline(0.5, color="0.5", lw=0.7, ls=":")
        ax.set_yticks(y)
        ax.set_yticklabels([j.split("_", 1)[1] for j in p.joints])
        ax.set_xlim(-0.05, 1.05)
        ax.set_title(f"{p.leg}  f = {p.f:.3f}", fontsize=9)
        ax.set_xlabel("x (eq. 6)")
    fig.suptitle("Rest posture: joint angles relative to their limits (paper Fig. 7c)", fontsize=10)
    fig.tight_layout()
    from .common import save_figure

    save_figure(fig, path, dpi=110)
    plt.close(fig)
