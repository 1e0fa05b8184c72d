"""How far one ulp in exp() moves a CPG: why the kernels keep libm's exp.

The half-centre oscillator (networks/examples/half_center.yaml) is run for 1 s (10,000 steps of
0.1 ms) with the network kernel as it is, and with every exp() of the kernel multiplied by
(1 + 2⁻⁵²) or (1 − 2⁻⁵³): the bias of one ulp that a faster, vectorisable exp could have.
Prints the largest |ΔV| (mV) over the run. A batched kernel must equal separate runs to
1e-12 mV (tests/sweep/test_batched.py), so it keeps libm's exp.

    python benchmarks/exp_sensitivity.py
"""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
from numba import njit

import sns_compiler as sns
import sns_compiler.kernel as kernel
from sns_compiler.kernel import StepInputs

ROOT = Path(__file__).resolve().parents[1]
STEPS = 10_000


def biased_kernel(name: str, factor: float):
    """The kernel's source with every ``np.exp(x)`` replaced by ``np.exp(x) * factor``."""
    src = inspect.getsource(kernel._steps).replace("def _steps(", f"def {name}(").replace("np.exp(", "_exp(")

    @njit(inline="always")
    def _exp(x):
        return np.exp(x) * factor

    namespace = dict(kernel.__dict__, _exp=_exp)
    exec(compile(src, name, "exec"), namespace)  # noqa: S102 - our own kernel's source
    return njit(nogil=True)(namespace[name])


def trace(fn, net) -> np.ndarray:
    """V of every neuron after each of STEPS steps (mV)."""
    sim = sns.Simulator(net, dt=0.1)
    out = np.zeros((STEPS, net.n_neurons))
    e = np.zeros(0, dtype=np.int64)
    inputs = StepInputs(np.zeros((STEPS, 0)), np.zeros(1, dtype=np.int64), e,
                        np.arange(net.n_neurons, dtype=np.int64), out)
    fn(STEPS, 0.1, sim._net_arrays, sim._state, inputs, 1, 0)
    return out


def main() -> None:
    net = sns.compile_file(ROOT / "networks" / "examples" / "half_center.yaml")
    exact = trace(biased_kernel("k_exact", 1.0), net)
    for label, factor in (("+1 ulp", 1.0 + 2.0**-52), ("-1 ulp", 1.0 - 2.0**-53)):
        d = np.abs(trace(biased_kernel("k_biased", factor), net) - exact)
        print(f"exp {label}: largest |dV| over 1 s {d.max():.3e} mV (after 1 s: {d[-1].max():.3e} mV)")


if __name__ == "__main__":
    main()
