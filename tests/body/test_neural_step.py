"""The default neural step (0.1 ms, bodies/simroach2/simroach2.yaml) is fine for the PI joint
controllers the tuning uses (C = 2 nF, G_m = 1 µS: τ = C/G_m = 2 ms, the network's fastest).

Exponential Euler is exact for conductances held over a step; what a step adds is the hold of
the synaptic activations, an error of order dt/τ per step that does not accumulate in a stable
network. Against a 0.01 ms reference, a commanded-position step through the whole controller
(error neurons, integrator, motor neurons) stays within 1.5 % of each trace's range at 0.1 ms
(measured: motor neuron 0.83 %, error neuron 0.98 %, integral neuron 1.17 %).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sns_compiler.body.mapping import load_mapping
from sns_compiler.testing import Harness

ROOT = Path(__file__).resolve().parents[2]
LIB = ROOT / "networks" / "lib" / "pi_controller.yaml"


def _traces(dt: float) -> dict[str, np.ndarray]:
    h = Harness.template(LIB, "pi_controller", params={"theta_min": -1.0, "theta_max": 1.0, "C": "2 nF",
                                                        "k_P": 1.0, "k_I": 6.0}, dt=dt)
    res = h.run("200 ms", drive={"cp": ("step", "5 nA", "20 ms")}, record=["mn_pos", "err_pos", "int_pos"],
                record_every=int(round(0.1 / dt)))
    return {k: res.u(k) for k in ("mn_pos", "err_pos", "int_pos")}


def test_mapping_default_is_0_1_ms():
    assert load_mapping(ROOT / "bodies" / "simroach2" / "simroach2.yaml").dt_neural == pytest.approx(0.1)


def test_pi_controller_at_0_1_ms_matches_a_fine_step():
    ref, coarse = _traces(0.01), _traces(0.1)
    for name in ref:
        n = min(len(ref[name]), len(coarse[name]))
        err = np.abs(coarse[name][:n] - ref[name][:n]).max()
        rng = np.ptp(ref[name])
        print(f"{name}: max |dU| {err:.3f} mV over a range of {rng:.2f} mV ({100 * err / rng:.2f} %)")
        assert rng > 1.0 and err < 0.015 * rng
