"""Imported AnimatLab files run by the project's compiler and kernel against an independent
numpy transcription of AnimatLab's own update (animatlab_reference.py), on files of our own."""

from __future__ import annotations

from pathlib import Path

import animatlab_reference as ref  # noqa: I001 (tests/importers is on sys.path)
import numpy as np
import pytest

import sns_compiler as sns
from sns_compiler.importers.animatlab import import_file, write_outputs

DATA = Path(__file__).parent / "data"


def run_both(tmp_path: Path, name: str, duration_s: float, **ref_kw):
    """(imported result, our recording, reference (t, {ID: V}))."""
    r = import_file(DATA / name)
    path = write_outputs(r, tmp_path / "net.yaml")[0]
    names = r.outputs[0].neuron_names
    rec = sns.Simulator(sns.compile_file(path)).run(duration_s * 1000.0, record=list(names.values()))
    return r, rec, ref.run(r.project, r.project.modules[0], duration_s, **ref_kw)


def max_dv(r, rec, V, skip=()) -> dict[str, float]:
    names = r.outputs[0].neuron_names
    return {
        names[i]: float(np.max(np.abs(rec[names[i]][1:] - v))) for i, v in V.items() if names[i] not in skip
    }


@pytest.mark.parametrize(
    "name", ["graded_pair.asim", "stimuli.asim", "project.aproj", "nap_half_center.asim"]
)
def test_kernel_reproduces_the_imported_model_exactly(tmp_path, name):
    """Same model (AnimatLab's update with the file's decimal values): the traces agree to
    rounding over the whole run, stimuli, Size scaling and NaP (both gates with AnimatLab's
    voltage-dependent τ) included."""
    r, rec, (t, V) = run_both(tmp_path, name, 0.5 if "nap" not in name else 2.0, single=False)
    assert len(t) == len(rec.t) - 1
    diffs = max_dv(r, rec, V, skip=("square",))
    assert max(diffs.values()) < 1e-9, diffs
    # the network is not trivially at rest
    assert max(np.ptp(v) for v in V.values()) > 2.0


def test_unmapped_stimulus_is_the_only_difference(tmp_path):
    r, rec, (t, V) = run_both(tmp_path, "stimuli.asim", 0.5)
    diffs = max_dv(r, rec, V)
    # the t² equation is not imported: that neuron alone differs from AnimatLab
    assert diffs.pop("square") > 0.05
    # AnimatLab's single-precision fields (time step, currents) give differences < 1e-6 mV
    assert max(diffs.values()) < 1e-6, diffs


def test_nap_half_center_against_animatlab(tmp_path):
    """AnimatLab's own update, single-precision fields included (τ_M = T·M∞·√z, the language's
    tau_m_max): the period agrees within 0.1 %, and the first 0.3 s within 0.2 mV."""
    r, rec, (t, V) = run_both(tmp_path, "nap_half_center.asim", 4.0)
    names = r.outputs[0].neuron_names
    for nid, v in V.items():
        ours = rec[names[nid]][1:]
        p_ref = ref.period_s(t, v, -40.0, 1500.0)
        p_ours = ref.period_s(t, ours, -40.0, 1500.0)
        assert 0.35 < p_ref < 0.45
        assert p_ours == pytest.approx(p_ref, rel=1e-3)
        early = t < 300.0
        assert np.max(np.abs(ours[early] - v[early])) < 0.2
