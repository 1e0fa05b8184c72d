"""The body leg rig runs the PI network with the gains it is given (sns_compiler.design.body_rig).

With G_syn,P = G_syn,I = 0 a motor neuron of pi_controller has no synaptic input: it stays at
E_r = -60 mV exactly (V∞ = G_m·E_r/G_m, and V starts there), whatever the error. A rig that
set the gains in the network's arrays after its simulator had derived the kernel's arrays from
them would keep the template's own gains on part of the synapses, and the motor neurons would
follow the error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
GEN = ROOT / "bodies" / "simroach2" / "generated" / "params.yaml"


@pytest.fixture(scope="module")
def rig():
    from sns_compiler.body.mapping import load_mapping
    from sns_compiler.design.specs import joint_specs
    from sns_compiler.design.stages import load_body, rest_angles

    spec = joint_specs(load_body(MAPPING), GEN, ["L1_FTi"])["L1_FTi"]
    return spec, rest_angles(GEN), load_mapping


def test_zero_gains_leave_the_motor_neurons_at_rest(rig):
    from sns_compiler.design.body_rig import run_body_rig

    spec, rest, load_mapping = rig
    _, th, ve, vf = run_body_rig(load_mapping(MAPPING), spec, rest, 0.0, 0.0, *spec.T_max0[::-1])
    assert np.all(np.isfinite(th))
    assert np.all(ve == -60.0) and np.all(vf == -60.0)
    # the control: with gains the motor neurons follow the steps of the reference
    _, _, ve, vf = run_body_rig(load_mapping(MAPPING), spec, rest, 0.3, 1.5, *spec.T_max0[::-1])
    assert np.ptp(ve) > 1.0 and np.ptp(vf) > 1.0
