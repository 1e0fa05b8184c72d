"""The mapping file: loading, unit conversion, imports, and positioned errors."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from sns_compiler.body.mapping import load_mapping
from sns_compiler.errors import SNSError

ROOT = Path(__file__).resolve().parents[2]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
BAD = Path(__file__).resolve().parent / "bad_mappings"
URDF = ROOT / "bodies" / "simroach2" / "simroach2.urdf"
PARAMS = ROOT / "bodies" / "simroach2" / "generated" / "params.yaml"


@pytest.fixture(scope="module")
def mapping():
    return load_mapping(MAPPING)


def test_simroach2_mapping(mapping):
    assert len(mapping.joints) == 30 and len(mapping.muscles) == 60
    assert mapping.dt_physics_ms == pytest.approx(0.5)  # ms
    assert mapping.dt_neural == pytest.approx(0.1)  # ms
    assert mapping.substeps == 5
    assert mapping.solver_iterations == 30
    assert mapping.max_tilt == pytest.approx(math.pi / 3)  # 60 deg
    assert mapping.height_band == pytest.approx((0.3, 4.0))  # cm
    assert mapping.foot_max_force == pytest.approx(2000.0)  # 0.02 N in dyn
    assert mapping.gravity == pytest.approx(981.0)
    m = mapping.muscles[0]
    assert m.params["k_se"] == pytest.approx(4.5e4)  # 45 N/m in dyn/cm
    assert m.params["k_pe"] == pytest.approx(1.124e4)
    assert m.params["b"] == pytest.approx(100.0)  # 0.1 N*s/m in dyn*s/cm
    assert m.params["S_m"] == pytest.approx(0.4) and m.params["x_off"] == pytest.approx(-50)
    assert {f.name for f in mapping.feet} == {"L1", "L2", "L3", "R1", "R2", "R3"}
    kinds = [s.kind for s in mapping.sensors]
    assert kinds.count("joint_angle") == 30 and kinds.count("load") == 6
    assert kinds.count("contact") == 6


def test_angle_gain_is_the_pi_controllers_A(mapping):
    s = next(s for s in mapping.sensors if s.target == "L1_ThC2")
    # joint range [-0.6, 0.6] rad: A = G_m·R/(θmax − θmin) = 1 µS·20 mV/1.2 rad; no offset (the
    # PI controller's perceived-position neuron carries B = −A·θmin as its bias)
    assert s.A == pytest.approx(20 / 1.2, rel=1e-9) and s.B == 0.0


def test_angle_range_maps_to_0_R(tmp_path):
    f = _write(tmp_path, 'time: {physics: "0.5 ms", neural: "0.1 ms"}\n'
               'muscle_defaults: {k_se: "45 N/m", k_pe: "11.24 N/m", b: "0.1 N*s/m", '
               'S_m: "0.4 /mV", x_off: "-50 mV"}\n'
               'sensors:\n  - {neuron: x, joint_angle: L1_ThC2, range: ["-0.6 rad", "0.6 rad"], '
               'current: "20 nA"}\n')
    s = load_mapping(f).sensors[0]
    # range [-0.6, 0.6] rad -> 0..20 nA: A = 20/1.2 nA/rad, B = -A·(-0.6)
    assert s.A == pytest.approx(20 / 1.2) and s.B == pytest.approx(10.0)
    assert s.A * s.lo + s.B == pytest.approx(0.0) and s.A * s.hi + s.B == pytest.approx(20.0)


def test_load_gain_units(mapping):
    s = next(s for s in mapping.sensors if s.kind == "load")
    assert s.A == pytest.approx(0.01)  # 1 nA/mN = 0.01 nA/dyn


def test_passive_from_generated_file(mapping):
    p = mapping.passive["L1_ThC2"]
    assert p["k_pass"] > 0 and p["c_pass"] > 0 and p["x_rest"] > 0
    # x_rest is the flexor's rest length (shared attachments)
    ms = mapping.muscle_set()
    i = [k for k, n in enumerate(ms.names) if n == "L1_ThC2.flexor"][0]
    assert ms.L_rest[i] == pytest.approx(p["x_rest"], rel=1e-5)


def _write(tmp_path, text):
    f = tmp_path / "m.yaml"
    f.write_text(f"body: {URDF}\nimport: {PARAMS}\n" + text, encoding="utf-8")
    return f


def test_muscle_entry_overrides_a_default(tmp_path):
    f = _write(tmp_path, 'time: {physics: "0.2 ms", neural: "0.2 ms"}\n'
               'muscle_defaults: {k_se: "45 N/m", k_pe: "11.24 N/m", b: "0.1 N*s/m", '
               'S_m: "0.4 /mV", x_off: "-50 mV"}\n'
               'joints:\n  L1_CTr:\n    flexor: {motor_neuron: x, b: "0.2 N*s/m"}\n')
    m = load_mapping(f)
    mu = {x.name: x for x in m.muscles}
    assert mu["L1_CTr.flexor"].params["b"] == pytest.approx(200.0)
    assert mu["L1_CTr.extensor"].params["b"] == pytest.approx(100.0)
    assert mu["L1_CTr.flexor"].motor_neuron == "x"
    assert m.substeps == 1


def test_missing_import_and_body(tmp_path):
    f = tmp_path / "m.yaml"
    f.write_text('body: nowhere.urdf\ntime: {physics: "0.1 ms", neural: "0.1 ms"}\n')
    with pytest.raises(SNSError) as ei:
        load_mapping(f)
    d = ei.value.diagnostics[0]
    assert (d.loc.line, d.loc.col) == (1, 7) and "not found" in d.message


CASES = [
    # file, line, col, text in the message
    ("unknown_key.yaml", 6, 3, "unknown key 'nueral' (did you mean 'neural'?)"),
    ("bad_unit.yaml", 6, 9, "expected a stiffness such as '45 N/m', found force '45 N'"),
    ("not_divisor.yaml", 6, 11, "does not divide the physics step"),
    ("unknown_joint.yaml", 7, 3, "unknown actuated joint 'L2_CTR' (did you mean 'L2_CTr'?)"),
    ("computed_override.yaml", 10, 7, "'T_max' of L1_ThC2.flexor is a computed parameter"),
    ("sensor_two_kinds.yaml", 10, 5, "has 2 of joint_angle, load, contact"),
    ("unknown_foot.yaml", 9, 23, "unknown foot 'L4'"),
    ("missing_hill.yaml", 5, 18, "Hill parameter 'k_se' is given nowhere for 60 muscle(s)"),
    ("load_gain_dim.yaml", 9, 33, "is not a current per force"),
    ("foot_base_link.yaml", 7, 14, "foot 'L1' names the base link 'thorax'"),
    ("two_feet_one_link.yaml", 8, 14, "feet 'L1' and 'L2' name the same link 'L1_tarsus'"),
    ("negative_foot_cap.yaml", 5, 25, "foot_max_force -0.02 N is not positive"),
    ("huge_physics_step.yaml", 4, 17, "physics step 1e6 s is out of range"),
    ("huge_substeps.yaml", 4, 33, "gives 100000000 neural steps per physics step"),
    ("mujoco_section_pybullet.yaml", 5, 1, "a 'mujoco' section with time.engine 'pybullet'"),
]


@pytest.mark.parametrize("name,line,col,text", CASES)
def test_bad_mapping(name, line, col, text):
    path = BAD / name
    with pytest.raises(SNSError) as ei:
        load_mapping(path)
    diags = [d for d in ei.value.diagnostics if text in d.message]
    assert diags, str(ei.value)
    d = diags[0]
    assert Path(d.loc.file).name == name
    assert (d.loc.line, d.loc.col) == (line, col)
    assert d.expected or "expected" in d.message  # found vs expected
    # the position points at the offending text in the file
    src = path.read_text().splitlines()[line - 1]
    assert src[col - 1:].strip()


def test_error_in_generated_file_points_into_it(tmp_path):
    bad = tmp_path / "params.yaml"
    # spoil the first k_pass value, quoted or not (the design tools write it unquoted)
    text = re.sub(r'k_pass: ("?)', r'k_pass: \1x', PARAMS.read_text(), count=1)
    bad.write_text(text)
    f = tmp_path / "m.yaml"
    f.write_text(f'body: {URDF}\nimport: params.yaml\n'
                 'time: {physics: "0.1 ms", neural: "0.1 ms"}\n'
                 'muscle_defaults: {k_se: "45 N/m", k_pe: "11.24 N/m", b: "0.1 N*s/m", '
                 'S_m: "0.4 /mV", x_off: "-50 mV"}\n')
    with pytest.raises(SNSError) as ei:
        load_mapping(f)
    d = ei.value.diagnostics[0]
    assert Path(d.loc.file).name == "params.yaml"
    line = next(i for i, s in enumerate(text.splitlines(), 1) if re.search(r'k_pass: "?x', s))
    assert d.loc.line == line and "k_pass" in d.message
    assert not math.isnan(d.loc.col)


@pytest.mark.parametrize("key,old,new,text", [
    ("S_m", "S_m: 0.4 /mV", "S_m: -0.4 /mV", "'S_m' of L1_ThC2.flexor is -0.4"),
    ("T_max", "T_max: ", "T_max: -", "'T_max' of L1_ThC2.flexor is -"),
    ("rest_length", "rest_length: ", "rest_length: -", "'rest_length' of L1_ThC2.flexor is -"),
    ("x_rest", "x_rest: ", "x_rest: -", "'x_rest' of L1_ThC2 is -"),
])
def test_negative_computed_values_are_refused(tmp_path, key, old, new, text):
    """Values of the generated parameter file that would run but are wrong: each is an error at
    its own line in that file (the first muscle's entry is changed)."""
    import shutil

    shutil.copy(URDF, tmp_path / "simroach2.urdf")
    gen = PARAMS.read_text()
    i = gen.index(old)
    (tmp_path / "params.yaml").write_text(gen[:i] + new + gen[i + len(old):])
    f = tmp_path / "m.yaml"
    f.write_text('body: simroach2.urdf\nimport: params.yaml\ntime: {physics: "0.5 ms", neural: "0.1 ms"}\n'
                 'muscle_defaults: {k_se: "45 N/m", k_pe: "11.24 N/m", b: "0.1 N*s/m"}\n')
    with pytest.raises(SNSError) as ei:
        load_mapping(f)
    d = next(d for d in ei.value.diagnostics if text in d.message)
    assert d.loc.file.endswith("params.yaml")
    line = (tmp_path / "params.yaml").read_text().splitlines()[d.loc.line - 1]
    assert key in line


def test_zero_length_muscle_is_refused(tmp_path):
    import re
    import shutil

    shutil.copy(URDF, tmp_path / "simroach2.urdf")
    gen = PARAMS.read_text()
    # the first flexor's two attachment points both at the joint origin: the parent point at
    # the joint's xyz in the parent frame, the child point at 0 in the child frame
    m = load_mapping(MAPPING)
    J = m.model.joints["L1_ThC2"]
    px, py, pz = (float(v) for v in J.xyz)
    three = r"      - [^\n]*\n" * 3
    pattern = r"(  L1_ThC2:\n    flexor:\n      parent_point:\n)" + three + r"      child_point:\n" + three
    gen = re.sub(pattern,
                 lambda mm: mm.group(1) + f"      - {px} cm\n      - {py} cm\n      - {pz} cm\n"
                 "      child_point:\n      - 0 cm\n      - 0 cm\n      - 0 cm\n", gen, count=1)
    (tmp_path / "params.yaml").write_text(gen)
    f = tmp_path / "m.yaml"
    f.write_text('body: simroach2.urdf\nimport: params.yaml\ntime: {physics: "0.5 ms", neural: "0.1 ms"}\n'
                 'muscle_defaults: {k_se: "45 N/m", k_pe: "11.24 N/m", b: "0.1 N*s/m"}\n')
    with pytest.raises(SNSError, match="attachment points coincide"):
        load_mapping(f)



def test_every_section_reports_its_errors_in_one_load(tmp_path):
    """The section resolvers share one error collector: one error in each of six sections (stop,
    world, joints, muscle_defaults, feet, sensors) gives exactly six diagnostics, in section
    order, each at its own value; none stops the others, and none is reported twice (the bad
    k_se default is not reported again for each of the 60 muscles that would take it)."""
    f = _write(tmp_path, 'time: {physics: "0.5 ms", neural: "0.1 ms"}\n'  # line 3
               'stop: {max_tilt: "3 cm"}\n'  # 4
               'world: {foot_max_force: "-1 N"}\n'  # 5
               'muscle_defaults: {k_se: "45 N", k_pe: "11.24 N/m", b: "0.1 N*s/m", '
               'S_m: "0.4 /mV", x_off: "-50 mV"}\n'  # 6
               'joints:\n  L2_CTR: {flexor: {motor_neuron: a}}\n'  # 7, 8
               'feet:\n  L1: {link: L1_tarsus, neuron: s, stick_above: "1 nA", release_below: "-50 mV"}\n'
               'sensors:\n  - {neuron: b, load: L4, gain: "1 nA/mN"}\n')  # 9-10, 11-12
    with pytest.raises(SNSError) as ei:
        load_mapping(f)
    got = [(d.loc.line, d.loc.col, d.message) for d in ei.value.diagnostics]
    assert [(line, col) for line, col, _ in got] == [(4, 18), (5, 25), (8, 3), (6, 25), (10, 49), (12, 23)]
    want = ["'stop.max_tilt': expected an angle", "foot_max_force -1 N is not positive",
            "unknown actuated joint 'L2_CTR'", "'k_se': expected a stiffness",
            "'stick_above': expected a voltage", "unknown foot 'L4'"]
    assert all(m.startswith(w) for (_, _, m), w in zip(got, want, strict=True)), got


def test_bad_default_out_of_range_is_reported_once(tmp_path):
    """A negative k_pe in muscle_defaults is one error at the default (not one per muscle)."""
    f = _write(tmp_path, 'time: {physics: "0.5 ms", neural: "0.1 ms"}\n'
               'muscle_defaults: {k_se: "45 N/m", k_pe: "-11.24 N/m", b: "0.1 N*s/m", '
               'S_m: "0.4 /mV", x_off: "-50 mV"}\n')
    with pytest.raises(SNSError) as ei:
        load_mapping(f)
    (d,) = ei.value.diagnostics
    # -11.24 N/m = -11.24e3 dyn / 1e2 cm = -1.124e4 dyn/cm
    assert (d.loc.line, d.loc.col) == (4, 41)
    assert d.message == "'k_pe' in muscle_defaults is -11240 (body units)" and d.expected == "> 0"


def test_times_inside_are_ms(tmp_path):
    """physics "0.2 ms" and neural "50 us": dt_physics_ms 0.2, dt_neural 0.05, 4 substeps; the
    PyBullet world gets its step in s (2e-4)."""
    f = _write(tmp_path, 'time: {physics: "0.2 ms", neural: "50 us"}\n'
               'muscle_defaults: {k_se: "45 N/m", k_pe: "11.24 N/m", b: "0.1 N*s/m", '
               'S_m: "0.4 /mV", x_off: "-50 mV"}\n')
    m = load_mapping(f)
    assert (m.dt_physics_ms, m.dt_neural, m.substeps) == (pytest.approx(0.2), pytest.approx(0.05), 4)
    assert m.world_settings().dt == pytest.approx(2e-4)


@pytest.mark.parametrize("name", [c[0] for c in CASES])
def test_bad_mapping_reports_one_problem_once(name):
    """Each file of bad_mappings has one mistake, reported once: no follow-on errors (before the
    resolvers shared one collector, a bad default was reported again for each of 60 muscles).
    The misspelt key is two diagnostics by design: the unknown key and the missing one."""
    with pytest.raises(SNSError) as ei:
        load_mapping(BAD / name)
    want = 2 if name == "unknown_key.yaml" else 1
    assert len(ei.value.diagnostics) == want, str(ei.value)
