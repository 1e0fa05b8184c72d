"""The body kernels' array bundles (sns_compiler.body.muscles) and their use by the body."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sns_compiler.body.muscles import MuscleParams, MuscleSet, MuscleState, PassiveSet

ROOT = Path(__file__).resolve().parents[2]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"


def _one(**kw):
    p = dict(k_se=[1.0], k_pe=[2.0], b=[3.0], l_width=[4.0], T_max=[5.0], S_m=[6.0], x_off=[7.0],
             y_off=[8.0], L_rest=[9.0])
    p.update(kw)
    return MuscleSet(["m"], [0], [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], **p)


def test_muscle_attributes_are_the_bundles_arrays():
    ms = _one()
    assert isinstance(ms.params, MuscleParams) and isinstance(ms.state, MuscleState)
    for i, f in enumerate(MuscleParams._fields[4:]):
        assert getattr(ms, f) is getattr(ms.params, f) and getattr(ms, f)[0] == i + 1.0
    assert ms.tension is ms.state.tension and ms.length[0] == 9.0  # starts at the rest length
    ms.T_max[:] = 50.0  # in place: the kernel sees it
    assert ms.params.T_max[0] == 50.0
    with pytest.raises(AttributeError):
        ms.T_max = np.array([1.0])  # rebinding would leave the bundle behind
    ps = PassiveSet([0], [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], [1.0], [2.0], [3.0])
    assert ps.k_pass is ps.params.k_pass and (ps.k_pass[0], ps.c_pass[0], ps.x_rest[0]) == (1.0, 2.0, 3.0)
    with pytest.raises(AttributeError):
        ps.k_pass = np.array([0.0])


def test_parameters_are_copied_not_aliased():
    T = np.array([5.0])
    ms = _one(T_max=T)
    T[0] = 99.0
    assert ms.T_max[0] == 5.0


def test_torques_do_not_depend_on_how_the_voltages_are_passed():
    """The body calls body_torques' compiled entry point (float64 C-contiguous voltages, the
    array checked once while it is the same object, as the closed loop's); anything else (a
    list, float32, a strided view) is converted first: the same torques, step by step, as a body
    given a fresh plain array every step."""
    from sns_compiler.body.mapping import load_mapping

    mp = load_mapping(MAPPING)
    a = mp.build_body(fixed_base=True, base_height=3.0)
    b = mp.build_body(fixed_base=True, base_height=3.0)
    c = mp.build_body(fixed_base=True, base_height=3.0)
    try:
        nm = len(mp.muscles)
        buf = np.zeros(nm)  # one array, refilled in place every step
        kinds = [lambda v: v.tolist(), lambda v: v.astype(np.float32), lambda v: np.repeat(v, 2)[::2],
                 lambda v: v.copy()]
        for k in range(40):
            V = -60.0 + 2.0 * ((np.arange(nm) + k) % 16)  # exact in float32 too
            a.step(V.copy())
            b.step(kinds[k % len(kinds)](V))
            buf[:] = V
            c.step(buf)
            for other in (b, c):
                np.testing.assert_array_equal(a.tau, other.tau)
                np.testing.assert_array_equal(a.muscles.tension, other.muscles.tension)
        assert a._entries.get(()) is not None and np.any(a.tau != 0.0)
    finally:
        for body in (a, b, c):
            body.world.close()
