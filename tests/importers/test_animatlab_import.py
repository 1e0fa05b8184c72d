"""sns import animatlab: reading, mapping, coverage, CLI and bad input, on small files of our own."""

from __future__ import annotations

import json
import random
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import sns_compiler as sns
from sns_compiler.cli import main
from sns_compiler.errors import SNSError
from sns_compiler.importers.animatlab import import_file, read_project, write_outputs
from sns_compiler.importers.animatlab.equation import EquationError, linear_infix, linear_postfix
from sns_compiler.importers.animatlab.mapping import sanitise

DATA = Path(__file__).parent / "data"


def doc(result):
    """The first output's YAML as data."""
    return yaml.safe_load(result.outputs[0].text)


# ---------------------------------------------------------------------------- names, equations


@pytest.mark.parametrize(
    ("name", "expected"),
    [("Comm. Vel.  3", "Comm_Vel_3"), ("1", "n1"), ("Flx HC", "Flx_HC"), ("...", "n"), ("a-b/c", "a_b_c")],
)
def test_names_are_sanitised(name, expected):
    assert sanitise(name) == expected


def test_linear_equations():
    assert linear_postfix("20,t,10,/,*") == (2.0, 0.0)
    assert linear_postfix("18,10,/,t,*,2,-") == (1.8, -2.0)
    assert linear_infix("2*t+0.5") == (2.0, 0.5)
    assert linear_infix("-(3+t)*2^2") == (-4.0, -12.0)
    assert linear_infix("t/4 - sqrt(16)") == (0.25, -4.0)
    for nonlinear in ("10*(1-cos(6.28*t/5))", "t*t", "1/t", "t^2", "exp(t)"):
        assert linear_infix(nonlinear) is None
    assert linear_postfix("t,t,*") is None
    for bad in ("2*", "(t", "foo(t)", "t,+"):
        with pytest.raises(EquationError):
            (linear_postfix if "," in bad else linear_infix)(bad)


# ---------------------------------------------------------------------------- mapping


def test_graded_pair_maps_size_and_units():
    r = import_file(DATA / "graded_pair.asim")
    d = doc(r)
    pre, post = d["neurons"]["Pre_Neuron_1"], d["neurons"]["n2"]
    # G_m = Size µS, C = TimeConst·Size nF
    assert (pre["G_m"], pre["C"], pre["E_r"]) == ("1 uS", "5 nF", "-60 mV")
    assert (post["G_m"], post["C"], post["E_r"]) == ("2 uS", "20 nF", "-55 mV")
    assert "AnimatLab neuron 'Pre. Neuron  1'" in pre["doc"]
    t = d["synapse_types"]["Transmit_k_1"]
    assert (t["E_syn"], t["E_lo"], t["E_hi"], t["g_max"]) == ("160 mV", "-60 mV", "-40 mV", "0.1 uS")
    # the synaptic conductance scales with the target's Size (2)
    assert d["synapses"] == [{"from": "Pre_Neuron_1", "to": "n2", "type": "Transmit_k_1", "g_max": "0.2 uS"}]
    assert d["stimuli"] == [
        {"input": "Drive", "kind": "constant", "value": "10 nA", "start": "100 ms", "stop": "400 ms"}
    ]
    assert d["record"] == ["n2"]
    assert d["simulation"] == {"dt": "0.1 ms", "duration": "500 ms"}
    cov = r.coverage
    assert cov.n_unmapped == 0
    assert cov.mapped == {
        "neuron": 2,
        "synapse": 1,
        "synapse type": 1,
        "stimulus": 1,
        "chart column": 1,
        "neural module": 1,
    }
    assert any("'Unused spiking'" in n for n in cov.notes)


def test_graded_pair_steady_state_is_the_analytic_one(tmp_path):
    """U_pre = I/G_m = 10 mV (half of the 20 mV range): a = 0.5, g = 0.2 µS·0.5 on G_m = 2 µS,
    U_post = g·a·(E_syn − E_r) / (G_m + g·a) = 0.1·215/2.1 mV."""
    r = import_file(DATA / "graded_pair.asim")
    path = write_outputs(r, tmp_path / "pair.yaml")[0]
    rec = sns.Simulator(sns.compile_file(path)).run(400.0, record=["Pre_Neuron_1", "n2"])
    assert rec["Pre_Neuron_1"][-1] == pytest.approx(-50.0, abs=1e-6)
    assert rec["n2"][-1] == pytest.approx(-55.0 + 0.1 * 215.0 / 2.1, abs=1e-6)


def test_nap_neuron_and_initial_state():
    d = doc(import_file(DATA / "nap_half_center.asim"))
    left, right = d["neurons"]["HC_left"], d["neurons"]["HC_right"]
    nap = left["nap"]
    assert nap == {
        "G_Na": "1.5 uS",
        "E_Na": "50 mV",
        "S_m": "0.05 /mV",
        "E_m": "-40 mV",
        "K_m": 1,
        "S_h": "-0.05 /mV",
        "E_h": "-60 mV",
        "K_h": 0.5,
        "tau_h_max": "300 ms",
        "tau_m_max": "2 ms",
    }
    # AnimatLab starts M = H = 0 at rest, or at the bottom of a burst with BurstInitAtBottom
    assert (left["m0"], left["h0"]) == (0, 0) and "V0" not in left
    assert (right["V0"], right["m0"], right["h0"]) == ("-52.592 mV", 0.0945, 0.0208)
    assert d["simulation"]["dt"] == "0.5 ms"


def test_every_stimulus_kind():
    r = import_file(DATA / "stimuli.asim")
    by_input: dict[str, list[dict]] = {}
    for s in doc(r)["stimuli"]:
        by_input.setdefault(s.pop("input"), []).append(s)
    assert by_input["Tonic_2nA"] == [
        {"kind": "constant", "value": "2 nA", "start": "50 ms", "stop": "150 ms"}
    ]
    # Repetitive: on 10 ms, off 20 ms from 100 ms; the burst (200 ms) ends at 300 ms
    assert by_input["Pulses"] == [
        {
            "kind": "pulse",
            "value": "3 nA",
            "start": "100 ms",
            "stop": "290 ms",
            "width": "10 ms",
            "period": "30 ms",
        }
    ]
    # Burst: 2 pulses of 5 ms per 50 ms burst period, and the one slice at EndTime (inclusive)
    bursts = by_input["Bursts"]
    assert [b["start"] for b in bursts] == [f"{x} ms" for x in (0, 10, 50, 60, 100, 110, 150, 160, 200)]
    assert bursts[-1]["stop"] == "200.1 ms"
    # linear CurrentOnEquation 1.8·t − 2 (t in s since the start, nA): a ramp
    assert by_input["Ramp"] == [
        {"kind": "ramp", "start": "100 ms", "stop": "300 ms", "offset": "-2 nA", "slope": "0.0018 nA/ms"}
    ]
    assert by_input["Always"] == [{"kind": "constant", "value": "0.5 nA", "start": "0 ms"}]
    # CurrentOff 0.5 nA between 3 nA pulses: a pulse train of 2.5 nA on a 0.5 nA base
    assert by_input["Base_and_pulses"] == [
        {
            "kind": "pulse",
            "value": "2.5 nA",
            "start": "0 ms",
            "stop": "497 ms",
            "width": "2 ms",
            "period": "5 ms",
        },
        {"kind": "constant", "value": "0.5 nA", "start": "0 ms"},
    ]
    cov = r.coverage
    (square,) = cov.unmapped["stimulus"]
    assert square.element.name == "Square" and "not linear" in square.reason
    assert any("'Off'" in n and "disabled" in n for n in cov.notes)


def test_gui_project_scales_subsystems_and_coverage():
    r = import_file(DATA / "project.aproj")
    d = doc(r)
    n = d["neurons"]
    assert list(n) == ["Sensory_1", "Burster", "Sensory_1_2"]  # the clash gets _2
    assert n["Sensory_1"]["I_bias"] == "1.5 nA"
    assert "subsystem 'Neural Subsystem / Pattern gen.'" in n["Burster"]["doc"]
    assert n["Burster"]["nap"]["G_Na"] == "0.75 uS"  # GMaxCa 1.5 µS per Size, Size 0.5
    assert n["Burster"]["nap"]["tau_h_max"] == "300 ms"  # 0.3 s (Scale None)
    # 0.05 µS exactly (Value × 10^Scale in decimal), × Size 0.5 of the target
    assert d["synapse_types"]["Graded_exc"]["g_max"] == "0.05 uS"
    assert d["synapses"][0]["g_max"] == "0.025 uS"
    assert d["stimuli"] == [
        {
            "input": "Slow_ramp",
            "kind": "ramp",
            "start": "50 ms",
            "stop": "150 ms",
            "offset": "0.5 nA",
            "slope": "0.002 nA/ms",
        }
    ]
    assert "# subsystem: Neural Subsystem / Pattern gen." in r.outputs[0].text
    cov = r.coverage
    reasons = {k: [u.reason for u in v] for k, v in cov.unmapped.items() if v}
    assert set(reasons) == {"neuron feature", "synapse", "adapter", "adapter link"}
    assert any("spiking chemical" in x for x in reasons["synapse"])
    assert any("electrical" in x for x in reasons["synapse"])
    assert "Noise of 2 mV" in reasons["neuron feature"][0]


def test_outputs_validate(tmp_path):
    for f in sorted(DATA.glob("*.a*")):
        for p in write_outputs(import_file(f), tmp_path / f"{f.stem}.yaml"):
            sns.load_graph(p)  # raises SNSError if invalid


def test_output_is_deterministic(tmp_path):
    a = import_file(DATA / "project.aproj").outputs[0].text
    b = import_file(DATA / "project.aproj").outputs[0].text
    assert a == b


# ---------------------------------------------------------------------------- CLI


def test_cli_prints_coverage_and_writes(tmp_path, capsys):
    out = tmp_path / "net.yaml"
    assert main(["import", "animatlab", str(DATA / "project.aproj"), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "coverage of" in text and "not imported: synapse 'Nicotinic ACh' (ID ln-spike)" in text
    assert out.exists()
    assert main(["validate", str(out)]) == 0


def test_cli_json(tmp_path, capsys):
    out = tmp_path / "net.yaml"
    assert main(["import", "animatlab", str(DATA / "project.aproj"), "-o", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["kinds"]["synapse"]["mapped"] == 1
    assert {u["id"] for u in rep["kinds"]["synapse"]["unmapped"]} == {"ln-spike", "ln-gap"}
    assert rep["unmapped_total"] == 5
    assert rep["outputs"] == [str(out)]


def test_cli_strict_refuses_unmapped_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "net.yaml"
    assert main(["import", "animatlab", str(DATA / "project.aproj"), "-o", str(out), "--strict"]) == 2
    err = capsys.readouterr().err
    assert "project.aproj:112:1: synapse 'Nicotinic ACh' (ID ln-spike) is not imported" in err
    assert "--strict: 5 element(s) not imported; nothing was written" in err
    assert not out.exists()
    # a file that maps completely passes --strict
    assert main(["import", "animatlab", str(DATA / "graded_pair.asim"), "-o", str(out), "--strict"]) == 0


# ---------------------------------------------------------------------------- bad input

#: hand-made bad files in data/bad and the error each gives (after the file name)
BAD = {
    "malformed.asim": ":3:3: malformed XML: mismatched tag",
    "bomb.asim": ":3:15: the file declares the XML entity 'lol'",
    "external.asim": ":2:55: the file declares the external XML entity 'xxe' (file:///etc/passwd)",
    "notanimatlab.asim": ":1:1: not an AnimatLab file: the root element is <html>",
    "empty.asim": ":1:1: malformed XML: no element found",
    "dangling.asim": ":74:1: synapse 'Transmit k=1' (ID cx-1): its target ID 'n-gone' names no element",
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_input_is_one_error_with_its_line(tmp_path, capsys, name):
    expected = BAD[name]
    src = DATA / "bad" / name
    out = tmp_path / "out.yaml"
    assert main(["import", "animatlab", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{src}{expected}" in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


def dangling(tmp_path: Path, old: str, new: str) -> Path:
    p = tmp_path / "dangling.asim"
    text = (DATA / "graded_pair.asim").read_text()
    assert old in text
    p.write_text(text.replace(old, new, 1))
    return p


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        (
            "<TargetID>n-post</TargetID>\n<Type>1</Type>",
            "<TargetID>n-gone</TargetID>\n<Type>1</Type>",
            ":74:1: synapse 'Transmit k=1' (ID cx-1): its target ID 'n-gone' names no element of the file",
        ),
        (
            "<SynapseTypeID>syn-tr</SynapseTypeID>",
            "<SynapseTypeID>syn-x</SynapseTypeID>",
            ":76:1: synapse 'connexion' (ID cx-1): its synapse type ID 'syn-x' names no synapse type",
        ),
        (
            "<TargetNodeID>n-pre</TargetNodeID>",
            "<TargetNodeID>n-gone</TargetNodeID>",
            ":95:1: stimulus 'Drive' (ID st-1): its target ID 'n-gone' names no element of the file",
        ),
        (
            "<RestingPot>-55</RestingPot>",
            "<RestingPot>-55 mV</RestingPot>",
            ":63:1: <RestingPot> value '-55 mV' is not a number",
        ),
    ],
)
def test_dangling_ids_and_bad_numbers(tmp_path, capsys, old, new, expected):
    src = dangling(tmp_path, old, new)
    out = tmp_path / "out.yaml"
    assert main(["import", "animatlab", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{src}{expected}" in err, err
    assert "Traceback" not in err
    assert not out.exists()


def test_api_raises_snserror():
    with pytest.raises(SNSError, match="AnimatLab file not found"):
        read_project(DATA / "missing.asim")


def test_console_script_has_no_traceback(tmp_path):
    src = DATA / "bad" / "bomb.asim"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "sns_compiler.cli",
            "import",
            "animatlab",
            str(src),
            "-o",
            str(tmp_path / "o.yaml"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr and "entity 'lol'" in r.stderr


def test_two_organisms_give_two_files(tmp_path, capsys):
    """One network file per neural module: the organism and module names are appended."""
    text = (DATA / "graded_pair.asim").read_text()
    a, b = text.index("<Organism>"), text.index("</Organism>") + len("</Organism>")
    second = text[a:b].replace("Test organism", "Second animal")
    src = tmp_path / "two.asim"
    src.write_text(text[:b] + "\n" + second + text[b:])
    out = tmp_path / "net.yaml"
    assert main(["import", "animatlab", str(src), "-o", str(out)]) == 0
    files = sorted(p.name for p in tmp_path.glob("net_*.yaml"))
    assert files == ["net_Second_animal_IntegrateFireSim.yaml", "net_Test_organism_IntegrateFireSim.yaml"]
    assert not out.exists()
    for f in files:
        assert main(["validate", str(tmp_path / f)]) == 0


def test_no_integrate_fire_module_is_an_error(tmp_path, capsys):
    src = tmp_path / "fr.asim"
    src.write_text(
        (DATA / "graded_pair.asim").read_text().replace("IntegrateFireSimModule", "FiringRateSimModule")
    )
    assert main(["import", "animatlab", str(src), "-o", str(tmp_path / "o.yaml")]) == 2
    err = capsys.readouterr().err
    assert "no IntegrateFireSim neural module (its neural modules: 'FiringRateSimModule')" in err
    assert not (tmp_path / "o.yaml").exists()


def test_truncated_files_never_crash(tmp_path):
    """Every prefix of a valid file either imports or is one SNSError (never another exception)."""
    data = (DATA / "project.aproj").read_bytes()
    src = tmp_path / "cut.aproj"
    outcomes = set()
    for n in range(0, len(data), 97):
        src.write_bytes(data[:n])
        try:
            import_file(src)
            outcomes.add("ok")
        except SNSError as exc:
            assert len(exc.diagnostics) == 1 and str(src) in str(exc)
            outcomes.add("error")
    assert outcomes == {"error"}  # a cut anywhere leaves unclosed elements


NUMBER = re.compile(r'(?<=>)-?[0-9.e+-]+(?=<)|(?<=Value=")-?[0-9.e+-]+(?=")')


@pytest.mark.parametrize(
    "name", ["graded_pair.asim", "project.aproj", "stimuli.asim", "nap_half_center.asim"]
)
def test_mutated_numbers_give_valid_networks_or_one_error(tmp_path, name):
    """Numbers replaced by 0, negatives, NaN, infinities, 1e400, 1e-300 (seeded): the import is an
    SNSError with a position, or its output validates; never another exception."""
    rng = random.Random(name)
    text0 = (DATA / name).read_text()
    spans = [m.span() for m in NUMBER.finditer(text0)]
    src = tmp_path / name
    seen = set()
    for _ in range(40):
        a, b = rng.choice(spans)
        src.write_text(
            text0[:a] + rng.choice(["0", "-1", "1e400", "nan", "1e-300", "inf", "-5", "1e30"]) + text0[b:]
        )
        try:
            r = import_file(src)
        except SNSError as exc:
            assert f"{src}:" in str(exc)
            seen.add("error")
            continue
        for p in write_outputs(r, tmp_path / "out.yaml"):
            sns.load_graph(p)
        seen.add("ok")
    assert seen == {"ok", "error"}


@pytest.mark.parametrize(
    ("module_s", "physics_s", "dt"),
    [
        ("0.001", "0.0006", "1.2 ms"),
        ("0.0001", "0.001", "0.1 ms"),
        ("0.0005", "0.0002", "0.6 ms"),
        ("0.00045", "0.0002", "0.4 ms"),
    ],
)
def test_module_step_is_a_whole_number_of_time_slices(tmp_path, module_s, physics_s, dt):
    """AnimatLab steps a module every round(TimeStep/slice) slices of the smallest step."""
    text = (DATA / "graded_pair.asim").read_text()
    text = text.replace("<TimeStep>0.0001</TimeStep>", f"<TimeStep>{module_s}</TimeStep>")
    text = text.replace(
        "<PhysicsTimeStep>0.001</PhysicsTimeStep>", f"<PhysicsTimeStep>{physics_s}</PhysicsTimeStep>"
    )
    src = tmp_path / "steps.asim"
    src.write_text(text)
    assert doc(import_file(src))["simulation"]["dt"] == dt


def test_an_output_that_does_not_validate_is_not_written(tmp_path):
    r = import_file(DATA / "graded_pair.asim")
    r.outputs[0].text = r.outputs[0].text.replace("G_m: 1 uS", "G_m: -1 uS", 1)
    with pytest.raises(SNSError, match="does not validate .*importer defect.*'G_m' must be > 0"):
        write_outputs(r, tmp_path / "net.yaml")
    assert not (tmp_path / "net.yaml").exists()


def test_output_over_the_input_or_into_a_missing_directory_is_refused(tmp_path, capsys):
    src = tmp_path / "pair.asim"
    src.write_bytes((DATA / "graded_pair.asim").read_bytes())
    assert main(["import", "animatlab", str(src), "-o", str(src)]) == 2
    assert "is the AnimatLab file being imported; nothing was written" in capsys.readouterr().err
    assert src.read_bytes() == (DATA / "graded_pair.asim").read_bytes()
    assert main(["import", "animatlab", str(src), "-o", str(tmp_path / "no" / "net.yaml")]) == 2
    assert "Traceback" not in capsys.readouterr().err
    assert not (tmp_path / "no").exists()
