"""The body's fastest joint-space mode keeps the default physics step stable, with margin.

An explicit (semi-implicit Euler) coupling of springs to the rigid bodies is stable while
ω·dt < 2; the margin kept is a factor 2: 2/ω_max ≥ 2·dt. A geometry or inertia edit that breaks
it fails here, where it is made, instead of as a flip in a walk.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from sns_compiler.body.mapping import load_mapping
from sns_compiler.body.modes import fastest_mode, stiffness_matrix
from sns_compiler.body.urdf_model import load_urdf

ROOT = Path(__file__).resolve().parents[2]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"


@pytest.fixture(scope="module")
def mapping():
    return load_mapping(MAPPING)


def test_default_step_keeps_a_factor_two_margin(mapping):
    mode = fastest_mode(mapping)
    print(f"fastest mode {mode.omega:.0f} rad/s in {mode.joints} ({mode.shares}); "
          f"2/omega = {mode.dt_limit * 1e3:.3f} ms, dt = {mapping.dt_physics_ms:g} ms")
    assert mode.dt_limit >= 2 * mapping.dt_physics_ms * 1e-3
    # the front leg's ThC joints (axes 20 deg apart, light linking bodies) carry it
    assert mode.joints[0].endswith(("ThC1", "ThC3")) and mode.joints[0][1] == "1"


def test_without_the_armature_the_margin_is_lost(mapping, tmp_path):
    """The same body with the linking bodies at the 2e-5 g·cm² inertia floor: the fastest mode
    is about twice as fast and 0.5 ms no longer keeps the margin (this test fails if the mode
    analysis stops seeing the linking bodies)."""
    text = (ROOT / "bodies" / "simroach2" / "simroach2.urdf").read_text()

    def floor(m):
        return re.sub(r'i(xx|yy|zz)="0\.001"', r'i\1="2e-05"', m.group(0))

    text, n = re.subn(r'<link name="[LR][123]_thc_[ab]">.*?</link>', floor, text, flags=re.S)
    assert n == 8  # thc_a of six legs, thc_b of the two front legs
    urdf = tmp_path / "simroach2.urdf"
    urdf.write_text(text)
    light = dataclasses.replace(mapping, urdf=urdf, model=load_urdf(urdf))
    mode = fastest_mode(light)
    assert mode.omega > 1.5 * fastest_mode(mapping).omega
    assert mode.dt_limit < 2 * mapping.dt_physics_ms * 1e-3


def test_stiffness_is_series_and_passive_springs(mapping):
    """K_jj = Σ k_se·(dL/dq)² over the joint's two muscles + k_pass·(dL/dq)², by hand at q = 0."""
    q = np.zeros(len(mapping.joints))
    K = stiffness_matrix(mapping, q)
    ms, ps = mapping.muscle_set(), mapping.passive_set()
    from sns_compiler.body.muscles import _length_and_slope

    j = 3
    expect = 0.0
    for m in np.flatnonzero(ms.joint == j):
        _, s = _length_and_slope(0.0, ms.pr[m], ms.cr0[m], ms.axis[m])
        expect += ms.k_se[m] * s * s
    e = int(np.flatnonzero(ps.joint == j)[0])
    _, s = _length_and_slope(0.0, ps.pr[e], ps.cr0[e], ps.axis[e])
    expect += ps.k_pass[e] * s * s
    assert K[j, j] == pytest.approx(expect, rel=1e-12)
    assert np.count_nonzero(K - np.diag(np.diag(K))) == 0
