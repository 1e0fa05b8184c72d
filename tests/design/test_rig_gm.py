"""The tuning rigs' angle map follows the PI controller's own G_m (a rig with G_m ≠ 1 µS).

pi_controller maps a joint angle to its perceived-position neuron as I = A·θ + B with
A = G_m·R/(θmax − θmin) and B = −A·θmin (the neuron's bias), so that U = R at θ = θmax and U = 0
at θmin, whatever G_m. A rig that assumed G_m = 1 µS would inject half the current into a
2 µS neuron: U = R/2 at θmax.
"""

from __future__ import annotations

import pytest

from sns_compiler.design.rig import PINetwork


@pytest.mark.parametrize("G_m", ["1 uS", "2 uS"])
def test_angle_map_reaches_R_at_theta_max(G_m):
    lo, hi = -0.6, 0.6
    pi = PINetwork(lo, hi, dt=0.1, extra={"G_m": G_m})
    g = float(G_m.split()[0])
    assert pi.A == pytest.approx(g * 20.0 / (hi - lo))
    sim = pi.sim
    sim.reset()
    for theta, U in ((hi, 20.0), (lo, 0.0), (0.5 * (lo + hi), 10.0)):
        sim.I_ext[pi.i_pp] = pi.A * theta
        sim.advance(2000)  # 200 ms: many membrane time constants
        assert sim.V[pi.i_pp] + 60.0 == pytest.approx(U, abs=1e-6)
