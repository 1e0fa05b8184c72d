"""Functional-subnetwork design rules for synthetic nervous systems, as pure functions.

Canonical units everywhere: mV, nA, µS, nF, ms (µS·mV = nA, nA/µS = mV, nF/µS = ms).
Every voltage is *relative to rest*: ``U = V − E_r`` and ``dE = E_syn − E_r,post``.
``R`` is the operating range of the graded synapses (normally 20 mV): a pre-synaptic neuron at
``U_pre`` activates a synapse by ``a = clip(U_pre/R, 0, 1)``.

Every rule is the post-synaptic steady state (§2.1 of ``docs/equations.md``):

```text
U* = (I_app + Σ g_i a_i dE_i) / (G_m + Σ g_i a_i)
```

solved for one conductance at a chosen operating point (usually ``U_pre = 0`` and ``U_pre = R``).
The rules are exact there and only approximate in between.

Each rule takes keyword-only floats, checks its validity range and raises :class:`RuleError`
(a ``ValueError``) naming the offending parameter and the violated constraint.

Each rule callable from YAML carries a :func:`rule` decorator stating its result and argument
dimensions; ``RULES``, ``ARG_DIMS`` (the dimension of every argument name) and ``RESULT_DIMS``
are built from those, ``SIGNATURES`` holds them per rule; ``DIMENSIONS`` maps each dimension name
to its canonical unit.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "ARG_DIMS",
    "DIMENSIONS",
    "RESULT_DIMS",
    "RULES",
    "SIGNATURES",
    "RuleError",
    "Signature",
    "addition",
    "angle_to_current",
    "angle_to_current_A",
    "angle_to_current_B",
    "cpg_g_syn",
    "differentiator_peak",
    "differentiator_peak_time",
    "differentiator_tau_slow",
    "division_denominator",
    "division_numerator",
    "h_inf",
    "integrator",
    "integrator_capacitance",
    "integrator_rate",
    "m_inf",
    "modulation",
    "nap_rest_at_R",
    "rule",
    "shunt",
    "steady_state",
    "subtraction",
    "synaptic_activation",
    "tau_h",
    "transmission",
]


class RuleError(ValueError):
    """A design rule was called outside its validity range.

    ``param`` names the offending argument; ``message`` (also ``str(err)``) states the rule,
    the constraint and the value found.
    """

    def __init__(self, param: str, message: str) -> None:
        super().__init__(message)
        self.param = param
        self.message = message

    def __str__(self) -> str:
        return self.message


# ---------------------------------------------------------------------------------------------
# registry for the YAML compiler: each rule states its result and argument dimensions with
# @rule next to its definition

#: dimension name → canonical unit. ``voltage_rate`` (mV/ms) is needed by ``max_slope`` and by
#: ``integrator_rate``'s result; radians count as dimensionless.
DIMENSIONS: dict[str, str] = {
    "dimensionless": "1",
    "voltage": "mV",
    "current": "nA",
    "time": "ms",
    "conductance": "uS",
    "capacitance": "nF",
    "per_voltage": "1/mV",
    "rate": "1/ms",
    "voltage_rate": "mV/ms",
}
"""Dimension name -> canonical unit of the rules' arguments and results (voltage_rate, mV/ms, for
max_slope and integrator_rate; radians count as dimensionless)."""


@dataclass(frozen=True)
class Signature:
    """A rule callable from YAML: its function, result dimension and argument dimensions."""

    name: str
    fn: Callable[..., float]
    result: str
    args: dict[str, str]


#: rule name → signature, in definition order
SIGNATURES: dict[str, Signature] = {}
"""Rule name -> its signature, in definition order."""
#: rule name → function (the rules callable from YAML)
RULES: dict[str, Callable[..., float]] = {}
"""Rule name -> function: the design rules callable from YAML."""
#: argument name → dimension, over all rules (an argument name has one dimension everywhere)
ARG_DIMS: dict[str, str] = {}
"""Argument name -> dimension, over all rules (an argument name has one dimension in every rule)."""
#: rule name → dimension of its result
RESULT_DIMS: dict[str, str] = {}
"""Rule name -> dimension of its result."""


def rule(result: str, **args: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Register a design rule for YAML: ``@rule("conductance", k="dimensionless", R="voltage")``.

    Every argument of the function must be given a dimension (a name of :data:`DIMENSIONS`), and
    an argument name keeps one dimension across all rules (so that the elaborator can fill it from
    the synapse and neurons a rule applies to).
    """

    def register(fn: Callable[..., Any]) -> Callable[..., Any]:
        params = list(inspect.signature(fn).parameters)
        if set(params) != set(args):
            raise TypeError(f"@rule for {fn.__name__}: dimensions for {sorted(args)}, arguments {params}")
        for name, dim in (("result", result), *args.items()):
            if dim not in DIMENSIONS:
                raise TypeError(f"@rule for {fn.__name__}: unknown dimension {dim!r} of {name}")
        for name, dim in args.items():
            if ARG_DIMS.setdefault(name, dim) != dim:
                raise TypeError(f"@rule for {fn.__name__}: {name} is {ARG_DIMS[name]} in other rules")
        SIGNATURES[fn.__name__] = Signature(fn.__name__, fn, result, {p: args[p] for p in params})
        RULES[fn.__name__] = fn
        RESULT_DIMS[fn.__name__] = result
        return fn

    return register


# ---------------------------------------------------------------------------------------------
# helpers


def _num(rule: str, name: str, value: Any) -> float:
    """Coerce ``value`` to a finite float or raise RuleError."""
    if isinstance(value, bool):
        raise RuleError(name, f"{rule}: {name} must be a number, found {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise RuleError(name, f"{rule}: {name} must be a number, found {value!r}") from None
    if not math.isfinite(x):
        raise RuleError(name, f"{rule}: {name} must be finite, found {x}")
    return x


def _positive(rule: str, name: str, value: float, unit: str = "") -> None:
    if not value > 0:
        raise RuleError(name, f"{rule}: {name} must be > 0, found {name} = {value:g}{unit}")


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _sigmoid(U: Any, S: float, E: float, K: float) -> Any:
    """z∞(U) = 1/(1 + K exp(S (E − U))), overflow-safe, scalar or array."""
    with np.errstate(over="ignore"):
        z = 1.0 / (1.0 + K * np.exp(S * (E - np.asarray(U, dtype=float))))
    return float(z) if np.ndim(z) == 0 else z


def _check_gate(rule: str, S: float, K: float, S_name: str, K_name: str) -> None:
    if S == 0:
        raise RuleError(S_name, f"{rule}: slope {S_name} must be non-zero, found 0")
    _positive(rule, K_name, K)


# ---------------------------------------------------------------------------------------------
# graded synapse


def synaptic_activation(U_pre: Any, *, R: float) -> Any:
    """Graded-synapse activation a = clip(U_pre/R, 0, 1) (dimensionless).

    U_pre [mV] relative to rest (scalar or array); R [mV] > 0 is the operating range
    (E_lo = E_r, E_hi = E_r + R).
    """
    R = _num("synaptic_activation", "R", R)
    _positive("synaptic_activation", "R", R, " mV")
    a = np.clip(np.asarray(U_pre, dtype=float) / R, 0.0, 1.0)
    return float(a) if np.ndim(a) == 0 else a


def steady_state(*, I_app: float, G_m: float, g: Any, a: Any, dE: Any) -> float:
    """Steady state of a leaky post-synaptic neuron, U* [mV] relative to rest.

    ``U* = (I_app + Σ g_i a_i dE_i) / (G_m + Σ g_i a_i)``

    I_app [nA]; G_m [µS] > 0; g [µS] ≥ 0, a (activation, 0…1) and dE [mV] are scalars or
    equal-length arrays (one entry per synapse). No NaP current.
    """
    rule = "steady_state"
    I_app = _num(rule, "I_app", I_app)
    G_m = _num(rule, "G_m", G_m)
    _positive(rule, "G_m", G_m, " µS")
    g_arr, a_arr, e_arr = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (g, a, dE))
    try:
        g_arr, a_arr, e_arr = np.broadcast_arrays(g_arr, a_arr, e_arr)
    except ValueError:
        raise RuleError("g", f"{rule}: g, a and dE must have matching shapes") from None
    for name, arr in (("g", g_arr), ("a", a_arr), ("dE", e_arr)):
        if not np.all(np.isfinite(arr)):
            raise RuleError(name, f"{rule}: {name} must be finite")
    if np.any(g_arr < 0):
        raise RuleError("g", f"{rule}: conductances g must be >= 0")
    if np.any((a_arr < 0) | (a_arr > 1)):
        raise RuleError("a", f"{rule}: activations a must lie in [0, 1]")
    ga = g_arr * a_arr
    return float((I_app + np.sum(ga * e_arr)) / (G_m + np.sum(ga)))


# ---------------------------------------------------------------------------------------------
# arithmetic subnetworks


def _transmission(rule: str, k: Any, R: Any, dE: Any, G_m: Any, I_bias: Any) -> float:
    k = _num(rule, "k", k)
    R = _num(rule, "R", R)
    dE = _num(rule, "dE", dE)
    G_m = _num(rule, "G_m", G_m)
    I_bias = _num(rule, "I_bias", I_bias)
    _positive(rule, "R", R, " mV")
    _positive(rule, "G_m", G_m, " µS")
    if k == 0:
        raise RuleError("k", f"{rule}: gain k must be non-zero (omit the synapse for k = 0)")
    kR = k * R
    if k > 0:
        if not dE > kR:
            raise RuleError(
                "dE",
                f"{rule}: gain k={_fmt(k)} needs dE > k·R = {_fmt(kR)} mV, found dE = "
                f"{_fmt(dE)} mV; raise dE or lower k",
            )
    elif not dE < kR:
        raise RuleError(
            "dE",
            f"{rule}: gain k={_fmt(k)} needs dE < k·R = {_fmt(kR)} mV, found dE = "
            f"{_fmt(dE)} mV; make dE more negative or lower |k|",
        )
    g = (kR * G_m - I_bias) / (dE - kR)
    if not g > 0:
        raise RuleError(
            "I_bias",
            f"{rule}: I_bias = {_fmt(I_bias)} nA already holds the target at or beyond k·R = "
            f"{_fmt(kR)} mV (g = {_fmt(g)} µS ≤ 0); need I_bias {'<' if k > 0 else '>'} "
            f"k·R·G_m = {_fmt(kR * G_m)} nA",
        )
    return g


@rule("conductance", k="dimensionless", R="voltage", dE="voltage", G_m="conductance", I_bias="current")
def transmission(*, k: float, R: float, dE: float, G_m: float = 1.0, I_bias: float = 0.0) -> float:
    """Signal-transmission synapse conductance g [µS] (§2.2).

    Makes ``U_post = k·R`` when ``U_pre = R``:  ``g = (k R G_m − I_bias) / (dE − k R)``.

    k: gain (dimensionless, ≠ 0); R [mV] > 0; dE = E_syn − E_r,post [mV]; G_m [µS] > 0 of the
    post neuron; I_bias [nA] tonic current into the post neuron.
    Validity: dE and k of the same sign with ``dE > kR`` (k > 0) or ``dE < kR`` (k < 0), and
    the result g > 0. The rule is exact at U_pre = R only; large |dE| keeps it near-linear.
    Example: R = 20, dE = 220, k = 1 → 0.1 µS.
    """
    return _transmission("transmission", k, R, dE, G_m, I_bias)


@rule("conductance", k="dimensionless", R="voltage", dE="voltage", G_m="conductance")
def addition(*, k: float, R: float, dE: float, G_m: float = 1.0) -> float:
    """Conductance g [µS] of one input of an addition network (§2.4).

    Each input uses the transmission rule (see :func:`transmission`) with its own gain k.
    Units and validity as for ``transmission`` with I_bias = 0. The inputs share the
    denominator ``G_m + Σ g_i a_i``, so the sum is *sub-additive*: with several inputs active
    ``U_post < Σ k_i U_i``; a large dE (small g) keeps the sum close to linear.
    Example: k = 1, dE = 220, U1 = U2 = 10 mV → U_post = 2·0.05·220/1.1 = 20 mV.
    """
    return _transmission("addition", k, R, dE, G_m, 0.0)


@rule("conductance", c="dimensionless", G_m="conductance")
def modulation(*, c: float, G_m: float = 1.0) -> float:
    """Modulation (divisive, shunting) synapse conductance g [µS] (§2.3).

    ``g = G_m (1/c − 1)`` so that a current-driven post neuron's voltage is scaled by the ratio
    c when the modulating neuron is at U_pre = R: ``U_post = I_app/(G_m + g) = c·I_app/G_m``.
    The synapse must use dE = 0 (E_syn = E_r,post); that is the caller's concern.
    c: dimensionless, 0 < c < 1; G_m [µS] > 0. Example: c = 0.05 → 19 µS.
    """
    rule = "modulation"
    c = _num(rule, "c", c)
    G_m = _num(rule, "G_m", G_m)
    _positive(rule, "G_m", G_m, " µS")
    if not 0 < c < 1:
        raise RuleError("c", f"{rule}: ratio c must satisfy 0 < c < 1, found c = {_fmt(c)}")
    return G_m * (1.0 / c - 1.0)


@rule("conductance", g_exc="conductance", dE_exc="voltage", dE="voltage", I_bias="current")
def subtraction(*, g_exc: float, dE_exc: float, dE: float, I_bias: float = 0.0) -> float:
    """Inhibitory conductance g_inh [µS] of a subtraction network (§2.5).

    Equal full-scale inputs (U1 = U2 = R) cancel, U_post = 0:
    ``g_inh = −(g_exc dE_exc + I_bias) / dE``.

    g_exc [µS] > 0 and dE_exc [mV] > 0: the excitatory (transmission) synapse; dE [mV] < 0 is
    the inhibitory synapse's reversal relative to rest; I_bias [nA] tonic current into the post
    neuron. Validity: result > 0. The output is half-wave rectified downstream (U < 0 does not
    activate synapses). Example: g_exc = 0.1, dE_exc = 220, dE = −40 → 0.55 µS.
    """
    rule = "subtraction"
    g_exc = _num(rule, "g_exc", g_exc)
    dE_exc = _num(rule, "dE_exc", dE_exc)
    dE = _num(rule, "dE", dE)
    I_bias = _num(rule, "I_bias", I_bias)
    _positive(rule, "g_exc", g_exc, " µS")
    if not dE_exc > 0:
        raise RuleError(
            "dE_exc",
            f"{rule}: excitatory dE_exc must be > 0, found dE_exc = {_fmt(dE_exc)} mV",
        )
    if not dE < 0:
        raise RuleError("dE", f"{rule}: inhibitory dE must be < 0 (below rest), found dE = {_fmt(dE)} mV")
    g = -(g_exc * dE_exc + I_bias) / dE
    if not g > 0:
        raise RuleError(
            "I_bias",
            f"{rule}: needs g_exc·dE_exc + I_bias > 0, found {_fmt(g_exc * dE_exc + I_bias)} nA",
        )
    return g


@rule("conductance", R="voltage", G_m="conductance", dE="voltage")
def shunt(*, R: float, G_m: float = 1.0, dE: float = -1.0) -> float:
    """Shunting synapse conductance g [µS] used by the multiplication (gating) network (§2.6).

    ``g = R G_m / |dE|`` puts a target driven by a tonic current ``I_app = R·G_m`` exactly at
    U = 0 when its shunting pre-neuron is at R. In the multiplication chain the control neuron
    shunts an interneuron and the interneuron shunts the output neuron; **the interneuron must
    receive the tonic drive R·G_m** (SNS-Toolbox's preset omits it and so does not multiply).

    R [mV] > 0; G_m [µS] > 0 of the target; dE [mV]: small negative reversal, −R < dE < 0
    (the FSA uses −1 mV). Example: R = 20, dE = −1 → 20 µS.
    """
    rule = "shunt"
    R = _num(rule, "R", R)
    G_m = _num(rule, "G_m", G_m)
    dE = _num(rule, "dE", dE)
    _positive(rule, "R", R, " mV")
    _positive(rule, "G_m", G_m, " µS")
    if not -R < dE < 0:
        raise RuleError(
            "dE",
            f"{rule}: shunting dE must be small and negative, −R < dE < 0 (−{_fmt(R)} < dE < 0 "
            f"mV; −1 mV is typical), found dE = {_fmt(dE)} mV",
        )
    return R * G_m / abs(dE)


@rule("conductance", k="dimensionless", R="voltage", dE="voltage", G_m="conductance", I_bias="current")
def division_numerator(*, k: float, R: float, dE: float, G_m: float = 1.0, I_bias: float = 0.0) -> float:
    """Numerator synapse g [µS] of a division network (§2.7): the transmission rule.

    ``U3 = g1 a1 dE1 / (G_m + g1 a1 + g2 a2) ≈ k U1 / (1 + (g2/G_m) U2/R)``.
    Units and validity as for :func:`transmission`.
    """
    return _transmission("division_numerator", k, R, dE, G_m, I_bias)


@rule("conductance", c="dimensionless", G_m="conductance", g_num="conductance")
def division_denominator(*, c: float, G_m: float = 1.0, g_num: float = 0.0) -> float:
    """Denominator (modulation, dE = 0) synapse g [µS] of a division network (§2.7).

    ``g2 = (G_m + g_num)(1/c − 1)`` makes the output scale by exactly c when the denominator
    neuron goes from 0 to R with the numerator at R. The numerator drives the output through a
    *conductance* g_num, which adds to the leak, so the plain modulation rule (g_num = 0, i.e.
    :func:`modulation`) is exact only for current drive and undershoots the ratio otherwise
    (SNS-Toolbox's DivisionNetwork: ratio 0.67 instead of 0.5).

    c: dimensionless, 0 < c < 1; G_m [µS] > 0; g_num [µS] ≥ 0 numerator conductance.
    """
    rule = "division_denominator"
    g_num = _num(rule, "g_num", g_num)
    if g_num < 0:
        raise RuleError("g_num", f"{rule}: g_num must be >= 0, found g_num = {_fmt(g_num)} µS")
    G_m = _num(rule, "G_m", G_m)
    _positive(rule, "G_m", G_m, " µS")
    c = _num(rule, "c", c)
    if not 0 < c < 1:
        raise RuleError("c", f"{rule}: ratio c must satisfy 0 < c < 1, found c = {_fmt(c)}")
    return (G_m + g_num) * (1.0 / c - 1.0)


# ---------------------------------------------------------------------------------------------
# dynamic subnetworks


@rule("conductance", R="voltage", dE="voltage", G_m="conductance")
def integrator(*, R: float, dE: float, G_m: float = 1.0) -> float:
    """Mutual-inhibition conductance g [µS] of the two-neuron integrator (§2.8).

    Two identical neurons, each with tonic ``I_app = R G_m``, inhibit each other with
    ``g = −R G_m / dE`` (dE < 0). Derivation: with both neurons in [0, R] and
    ``F = R − U1 − U2 + U1 U2/dE``, ``C dU1/dt = G_m F + I_in`` and ``C dU2/dt = G_m F``.
    So F = 0 is a line attractor, ``U2 = dE (R − U1)/(dE − U1)``, and the difference
    ``D = U1 − U2`` integrates exactly: ``dD/dt = I_in/C`` (see :func:`integrator_rate`).

    R [mV] > 0; dE [mV] < 0 (inhibitory reversal relative to rest); G_m [µS] > 0.
    Example: R = 20, dE = −40 → 0.5 µS.
    """
    rule = "integrator"
    R = _num(rule, "R", R)
    dE = _num(rule, "dE", dE)
    G_m = _num(rule, "G_m", G_m)
    _positive(rule, "R", R, " mV")
    _positive(rule, "G_m", G_m, " µS")
    if not dE < 0:
        raise RuleError("dE", f"{rule}: mutual inhibition needs dE < 0, found dE = {_fmt(dE)} mV")
    return -R * G_m / dE


@rule("voltage", R="voltage", dE="voltage")
def integrator_mid(*, R: float, dE: float) -> float:
    """The integrator's centre U_mid (mV): both sides equal on the line attractor, so D = 0.

    On the manifold R − U1 − U2 + U1·U2/ΔE = 0 the point U1 = U2 = U solves
    U² − 2ΔE·U + R·ΔE = 0, so U_mid = ΔE + sqrt(ΔE² − ΔE·R) (the root inside [0, R]).
    Worked: R = 20 mV, ΔE = −40 mV gives 8.990 mV. Valid for ΔE < 0 and R > 0.
    """
    R = _num("integrator_mid", "R", R)
    dE = _num("integrator_mid", "dE", dE)
    _positive("integrator_mid", "R", R, "mV")
    if dE >= 0:
        raise RuleError("dE", f"integrator_mid: the mutual inhibition needs dE < 0, found dE = {_fmt(dE)} mV")
    return dE + math.sqrt(dE * dE - dE * R)


@rule("capacitance", k_i="rate", G_m="conductance")
def integrator_capacitance(*, k_i: float, G_m: float = 1.0) -> float:
    """Membrane capacitance C [nF] of each integrator neuron (§2.8): ``C = G_m/(2 k_i)``.

    k_i [1/ms] > 0 is the integration gain: on average each side moves at
    ``dU/dt ≈ k_i · I_in/G_m`` (mean of the rates k_LL and k_UL, ≈ I_in/(2C)), and the
    difference D = U1 − U2 at ``I_in/C = 2 k_i I_in/G_m``. G_m [µS] > 0 (SNS-Toolbox fixes
    G_m = 1, giving C = 1/(2 k_i)). Example: k_i = 0.1 /ms → 5 nF.
    """
    rule = "integrator_capacitance"
    k_i = _num(rule, "k_i", k_i)
    G_m = _num(rule, "G_m", G_m)
    _positive(rule, "k_i", k_i, " /ms")
    _positive(rule, "G_m", G_m, " µS")
    return G_m / (2.0 * k_i)


@rule("voltage_rate", I="current", C="capacitance")
def integrator_rate(*, I: float, C: float) -> float:
    """Rate of the integrator difference D = U1 − U2: ``dD/dt = I/C`` [mV/ms].

    I [nA] current injected into one side; C [nF] > 0 capacitance of each neuron. Exact while
    both neurons stay inside [0, R] on the line attractor (see :func:`integrator`).
    """
    rule = "integrator_rate"
    I = _num(rule, "I", I)
    C = _num(rule, "C", C)
    _positive(rule, "C", C, " nF")
    return I / C


def _diff_taus(rule: str, tau_fast: Any, tau_slow: Any) -> tuple[float, float]:
    tf = _num(rule, "tau_fast", tau_fast)
    ts = _num(rule, "tau_slow", tau_slow)
    _positive(rule, "tau_fast", tf, " ms")
    if not ts > tf:
        raise RuleError(
            "tau_slow",
            f"{rule}: needs tau_slow > tau_fast = {_fmt(tf)} ms, found tau_slow = {_fmt(ts)} ms",
        )
    return tf, ts


@rule("time", tau_fast="time", R="voltage", max_slope="voltage_rate")
def differentiator_tau_slow(*, tau_fast: float, R: float, max_slope: float) -> float:
    """Slow time constant τ_s [ms] of the fast-minus-slow differentiator (§2.9).

    ``τ_s = τ_f + R/max_slope`` maps the largest expected input slope to an output of R (a ramp
    of slope r gives a steady difference r (τ_s − τ_f)). tau_fast [ms] > 0; R [mV] > 0;
    max_slope [mV/ms] > 0. The network is a band-pass (corner 1/τ_s), not an ideal derivative.
    Example: τ_f = 5, R = 20, max_slope = 0.1 → 205 ms.
    """
    rule = "differentiator_tau_slow"
    tau_fast = _num(rule, "tau_fast", tau_fast)
    R = _num(rule, "R", R)
    max_slope = _num(rule, "max_slope", max_slope)
    _positive(rule, "tau_fast", tau_fast, " ms")
    _positive(rule, "R", R, " mV")
    _positive(rule, "max_slope", max_slope, " mV/ms")
    return tau_fast + R / max_slope


@rule("time", tau_fast="time", tau_slow="time")
def differentiator_peak_time(*, tau_fast: float, tau_slow: float) -> float:
    """Time t* [ms] of the peak of the step response ``e^(−t/τ_s) − e^(−t/τ_f)`` (§2.9).

    ``t* = τ_f τ_s ln(τ_s/τ_f) / (τ_s − τ_f)``; 0 < tau_fast < tau_slow [ms].
    """
    tf, ts = _diff_taus("differentiator_peak_time", tau_fast, tau_slow)
    return tf * ts * math.log(ts / tf) / (ts - tf)


@rule("voltage", k="dimensionless", dU="voltage", tau_fast="time", tau_slow="time")
def differentiator_peak(*, k: float, dU: float, tau_fast: float, tau_slow: float) -> float:
    """Peak value [mV] of the step response ``k·dU·(e^(−t/τ_s) − e^(−t/τ_f))`` (§2.9).

    k: dimensionless gain; dU [mV] input step; 0 < tau_fast < tau_slow [ms]. The peak is at
    :func:`differentiator_peak_time`; the sign follows k·dU.
    """
    rule = "differentiator_peak"
    k = _num(rule, "k", k)
    dU = _num(rule, "dU", dU)
    tf, ts = _diff_taus(rule, tau_fast, tau_slow)
    t = tf * ts * math.log(ts / tf) / (ts - tf)
    return k * dU * (math.exp(-t / ts) - math.exp(-t / tf))


# ---------------------------------------------------------------------------------------------
# persistent-sodium (NaP) neuron and the half-centre CPG


@rule("dimensionless", U="voltage", S_m="per_voltage", E_m="voltage", K_m="dimensionless")
def m_inf(U: Any, *, S_m: float, E_m: float, K_m: float = 1.0) -> Any:
    """NaP activation m∞(U) = 1/(1 + K_m exp(S_m (E_m − U))) (dimensionless, §1.2).

    U [mV] relative to rest (scalar or array); S_m [1/mV] ≠ 0 (> 0 for activation);
    E_m [mV] relative to rest; K_m > 0 (1 by convention).
    """
    rule = "m_inf"
    S_m, E_m, K_m = (_num(rule, n, v) for n, v in (("S_m", S_m), ("E_m", E_m), ("K_m", K_m)))
    _check_gate(rule, S_m, K_m, "S_m", "K_m")
    return _sigmoid(U, S_m, E_m, K_m)


@rule("dimensionless", U="voltage", S_h="per_voltage", E_h="voltage", K_h="dimensionless")
def h_inf(U: Any, *, S_h: float, E_h: float, K_h: float = 0.5) -> Any:
    """NaP inactivation h∞(U) = 1/(1 + K_h exp(S_h (E_h − U))) (dimensionless, §1.2).

    U [mV] relative to rest (scalar or array); S_h [1/mV] ≠ 0 (< 0 for inactivation);
    E_h [mV] relative to rest; K_h > 0 (0.5 by convention).
    """
    rule = "h_inf"
    S_h, E_h, K_h = (_num(rule, n, v) for n, v in (("S_h", S_h), ("E_h", E_h), ("K_h", K_h)))
    _check_gate(rule, S_h, K_h, "S_h", "K_h")
    return _sigmoid(U, S_h, E_h, K_h)


@rule("time", U="voltage", tau_h_max="time", S_h="per_voltage", E_h="voltage", K_h="dimensionless")
def tau_h(U: Any, *, tau_h_max: float, S_h: float, E_h: float, K_h: float = 0.5) -> Any:
    """NaP inactivation time constant τ_h(U) [ms] (§1.2).

    ``τ_h = τ_h,max · h∞(U) · sqrt(K_h exp(S_h (E_h − U)))``. With x = K_h exp(S_h(E_h − U)),
    τ_h = τ_h,max √x/(1 + x), which peaks at **τ_h,max/2** at U = E_h + ln(K_h)/S_h.
    U [mV] (scalar or array); tau_h_max [ms] > 0; S_h [1/mV] ≠ 0; E_h [mV]; K_h > 0.
    """
    rule = "tau_h"
    tau_h_max = _num(rule, "tau_h_max", tau_h_max)
    _positive(rule, "tau_h_max", tau_h_max, " ms")
    S_h, E_h, K_h = (_num(rule, n, v) for n, v in (("S_h", S_h), ("E_h", E_h), ("K_h", K_h)))
    _check_gate(rule, S_h, K_h, "S_h", "K_h")
    with np.errstate(over="ignore", invalid="ignore"):
        # √x/(1+x) written to stay finite when x overflows
        half = 0.5 * S_h * (E_h - np.asarray(U, dtype=float)) + 0.5 * math.log(K_h)
        y = np.exp(-np.abs(half))  # = min(√x, 1/√x)
        t = tau_h_max * y / (1.0 + y * y)
    return float(t) if np.ndim(t) == 0 else t


def _nap_common(rule: str, args: dict[str, Any]) -> dict[str, float]:
    v = {n: _num(rule, n, x) for n, x in args.items()}
    if not v["S_m"] > 0:
        raise RuleError("S_m", f"{rule}: activation slope S_m must be > 0, found S_m = {_fmt(v['S_m'])} /mV")
    if not v["S_h"] < 0:
        raise RuleError(
            "S_h",
            f"{rule}: inactivation slope S_h must be < 0, found S_h = {_fmt(v['S_h'])} /mV",
        )
    _positive(rule, "K_m", v["K_m"])
    _positive(rule, "K_h", v["K_h"])
    _positive(rule, "G_m", v["G_m"], " µS")
    if not v["dE_Na"] > 0:
        raise RuleError("dE_Na", f"{rule}: dE_Na must be > 0, found dE_Na = {_fmt(v['dE_Na'])} mV")
    return v


def _mh(v: dict[str, float], U: float) -> float:
    return _sigmoid(U, v["S_m"], v["E_m"], v["K_m"]) * _sigmoid(U, v["S_h"], v["E_h"], v["K_h"])


@rule(
    "conductance",
    R="voltage",
    G_m="conductance",
    S_m="per_voltage",
    E_m="voltage",
    S_h="per_voltage",
    E_h="voltage",
    dE_Na="voltage",
    K_m="dimensionless",
    K_h="dimensionless",
)
def nap_rest_at_R(
    *,
    R: float,
    G_m: float,
    S_m: float,
    E_m: float,
    S_h: float,
    E_h: float,
    dE_Na: float,
    K_m: float = 1.0,
    K_h: float = 0.5,
) -> float:
    """NaP conductance G_Na [µS] that makes an uninhibited neuron rest at U* = R (§1.5a).

    ``G_Na = G_m R / (m∞(R) h∞(R) (dE_Na − R))`` (steady state with h = h∞(R)).
    R [mV] > 0 with R < dE_Na [mV]; G_m [µS] > 0; S_m [1/mV] > 0, S_h [1/mV] < 0;
    E_m, E_h [mV] relative to rest; K_m, K_h > 0.
    Examples (dE_Na = 110, R = 20): SNS-Toolbox sigmoids (S = ±0.05, E_m = 20, E_h = 0) →
    1.0485 µS; E_m = 40 → 1.949 µS; S = ±0.04581, E_m = 20 → 1.000 µS.
    """
    rule = "nap_rest_at_R"
    v = _nap_common(
        rule,
        dict(R=R, G_m=G_m, S_m=S_m, E_m=E_m, S_h=S_h, E_h=E_h, dE_Na=dE_Na, K_m=K_m, K_h=K_h),
    )
    _positive(rule, "R", v["R"], " mV")
    if not v["R"] < v["dE_Na"]:
        raise RuleError(
            "R",
            f"{rule}: needs R < dE_Na = {_fmt(v['dE_Na'])} mV, found R = {_fmt(v['R'])} mV",
        )
    mh = _mh(v, v["R"])
    if not mh > 0:
        raise RuleError("E_m", f"{rule}: m∞(R)·h∞(R) underflows to 0; the sigmoids are far from R")
    return v["G_m"] * v["R"] / (mh * (v["dE_Na"] - v["R"]))


@rule(
    "conductance",
    delta="voltage",
    G_m="conductance",
    G_Na="conductance",
    S_m="per_voltage",
    E_m="voltage",
    S_h="per_voltage",
    E_h="voltage",
    dE_Na="voltage",
    dE_syn="voltage",
    K_m="dimensionless",
    K_h="dimensionless",
)
def cpg_g_syn(
    *,
    delta: float,
    G_m: float,
    G_Na: float,
    S_m: float,
    E_m: float,
    S_h: float,
    E_h: float,
    dE_Na: float,
    dE_syn: float,
    K_m: float = 1.0,
    K_h: float = 0.5,
) -> float:
    """Mutual-inhibition conductance g_syn [µS] of a half-centre CPG from δ (§1.5b).

    δ is the equilibrium U of the inhibited neuron while its partner is fully active (U = R,
    synapse fully on) with h = h∞(δ). Setting dU/dt = 0:
    ``g_syn = (−δ G_m − δ G_Na m∞(δ)h∞(δ) + G_Na m∞(δ)h∞(δ) dE_Na) / (δ − dE_syn)``.
    δ > 0: spontaneous oscillator; δ < 0: latch (flip-flop); δ = 0: the bifurcation.

    delta [mV] with dE_syn < δ < dE_Na; G_m [µS] > 0; G_Na [µS] ≥ 0; sigmoid parameters as
    for :func:`nap_rest_at_R`; dE_syn [mV] < 0 is the inhibitory reversal **relative to the
    post neuron's rest** (E_syn − E_r; e.g. −100 − (−60) = −40 mV, not E_syn − R as in the
    SNS-Toolbox tutorial). Validity: result g_syn > 0.
    Examples (SNS-Toolbox sigmoids, G_Na = 1.0485, dE_syn = −40): δ = 0.01 → 0.5167,
    δ = −1 → 0.5499, δ = 0.1 → 0.5137, δ = 1 → 0.4852 µS.
    """
    rule = "cpg_g_syn"
    v = _nap_common(
        rule,
        dict(
            delta=delta, G_m=G_m, G_Na=G_Na, S_m=S_m, E_m=E_m, S_h=S_h, E_h=E_h,
            dE_Na=dE_Na, dE_syn=dE_syn, K_m=K_m, K_h=K_h,
        ),
    )  # fmt: skip
    d = v["delta"]
    if v["G_Na"] < 0:
        raise RuleError("G_Na", f"{rule}: G_Na must be >= 0, found G_Na = {_fmt(v['G_Na'])} µS")
    if not v["dE_syn"] < 0:
        raise RuleError(
            "dE_syn",
            f"{rule}: inhibitory dE_syn must be < 0 (relative to rest), found dE_syn = "
            f"{_fmt(v['dE_syn'])} mV",
        )
    if not d < v["dE_Na"]:
        raise RuleError(
            "delta",
            f"{rule}: needs delta < dE_Na = {_fmt(v['dE_Na'])} mV, found delta = {_fmt(d)} mV",
        )
    if not d > v["dE_syn"]:
        raise RuleError(
            "delta",
            f"{rule}: needs delta > dE_syn = {_fmt(v['dE_syn'])} mV, found delta = {_fmt(d)} mV",
        )
    x = v["G_Na"] * _mh(v, d)
    g = (-d * v["G_m"] - d * x + x * v["dE_Na"]) / (d - v["dE_syn"])
    if not g > 0:
        raise RuleError(
            "delta",
            f"{rule}: delta = {_fmt(d)} mV gives g_syn = {_fmt(g)} µS ≤ 0 (the NaP current cannot "
            f"hold the neuron at delta); lower delta or raise G_Na",
        )
    return g


# ---------------------------------------------------------------------------------------------
# sensory mapping


def _angle(rule: str, theta_min: Any, theta_max: Any, R: Any, G_m: Any) -> tuple[float, float]:
    t0 = _num(rule, "theta_min", theta_min)
    t1 = _num(rule, "theta_max", theta_max)
    R = _num(rule, "R", R)
    G_m = _num(rule, "G_m", G_m)
    _positive(rule, "R", R, " mV")
    _positive(rule, "G_m", G_m, " µS")
    if not t1 > t0:
        raise RuleError(
            "theta_max",
            f"{rule}: needs theta_max > theta_min = {_fmt(t0)} rad, found theta_max = {_fmt(t1)} rad",
        )
    A = G_m * R / (t1 - t0)
    return A, -A * t0


def angle_to_current(
    *, theta_min: float, theta_max: float, R: float, G_m: float = 1.0
) -> tuple[float, float]:
    """Coefficients (A [nA/rad], B [nA]) of ``I = A θ + B`` mapping [θ_min, θ_max] onto [0, R].

    ``A = G_m R/(θ_max − θ_min)``, ``B = −A θ_min``. theta_min < theta_max [rad]; R [mV] > 0;
    G_m [µS] > 0 of a neuron resting at E_r. Example: 0.5–2.5 rad → A = 10, B = −5 (§3.2).
    """
    return _angle("angle_to_current", theta_min, theta_max, R, G_m)


@rule("current", theta_min="dimensionless", theta_max="dimensionless", R="voltage", G_m="conductance")
def angle_to_current_A(*, theta_min: float, theta_max: float, R: float, G_m: float = 1.0) -> float:
    """Slope A [nA/rad] of :func:`angle_to_current` (radians are dimensionless)."""
    return _angle("angle_to_current_A", theta_min, theta_max, R, G_m)[0]


@rule("current", theta_min="dimensionless", theta_max="dimensionless", R="voltage", G_m="conductance")
def angle_to_current_B(*, theta_min: float, theta_max: float, R: float, G_m: float = 1.0) -> float:
    """Offset B [nA] of :func:`angle_to_current`."""
    return _angle("angle_to_current_B", theta_min, theta_max, R, G_m)[1]


@rule("conductance", dU="voltage", U0="voltage", dE="voltage", G_m="conductance")
def level_shift(*, dU: float, U0: float, dE: float, G_m: float = 1.0) -> float:
    """Conductance g [µS] that moves a neuron held at U0 (by its bias) to U0 + dU while the
    presynaptic neuron is at R (a = 1), through a synapse of reversal dE (relative to rest).

    Steady state ``(U0·G_m + g·dE)/(G_m + g) = U0 + dU`` gives ``g = G_m·dU/(dE − U0 − dU)``.
    Only a synapse whose reversal lies beyond the target can do it: when dU = 0 or dU points
    away from dE (an excitatory synapse asked to lower the level, an inhibitory one to raise it)
    the result is 0, so that an excitatory and an inhibitory synapse with the same dU leave
    exactly one of them active (a commanded position above or below its rest level).
    dU, U0, dE [mV]; G_m [µS] > 0. Example: U0 = 10, dU = 5, dE = 160 → 5/145 = 0.0345 µS;
    dE = −40 mV, dU = −5 → 5/45 = 0.111 µS.
    """
    rule = "level_shift"
    dU = _num(rule, "dU", dU)
    U0 = _num(rule, "U0", U0)
    dE = _num(rule, "dE", dE)
    G_m = _num(rule, "G_m", G_m)
    _positive(rule, "G_m", G_m, " µS")
    room = dE - U0 - dU
    if dU == 0 or (dU > 0) != (dE - U0 > 0):
        return 0.0
    if (dU > 0) != (room > 0) or room == 0:
        raise RuleError(
            "dU",
            f"{rule}: a synapse of dE = {_fmt(dE)} mV cannot move a neuron from U0 = {_fmt(U0)} mV "
            f"by dU = {_fmt(dU)} mV (the target lies beyond its reversal)",
        )
    return G_m * dU / room
