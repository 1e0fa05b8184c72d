"""The muscle and joint mapping file: binds a network to a body.

A mapping (YAML, e.g. ``bodies/simroach2/simroach2.yaml``) names the URDF, imports the file of
computed parameters (``import: generated/params.yaml``, written by the design tools) and adds:

* ``time``: ``physics`` and ``neural`` steps and the solver's ``solver_iterations``; the neural
  step must divide the physics step (``physics = k·neural``, k an integer): k neural steps run
  per physics step, with sensor currents and motor-neuron voltages held over the physics step
  (as AnimatLab does);
* ``world``: friction, the sticky-foot force cap, gravity;
* ``stop``: when a closed-loop run is stopped as failed: ``max_tilt`` (roll or pitch) and the
  thorax ``height`` band;
* ``motor_rest``: the motor-neuron voltage used for muscles bound to no neuron;
* ``muscle_defaults``: Hill parameters shared by all muscles (k_se, k_pe, b, S_m, x_off, ...);
* ``joints``: per actuated joint, ``flexor`` and ``extensor`` with their ``motor_neuron`` (and
  any Hill parameter not given elsewhere);
* ``sensors``: joint angle (``gain``/``offset`` as I = A·θ + B, or ``range`` mapped to
  0..``current``), foot ``load`` (vertical force carried by a tarsus: ground contact plus sticky
  constraint), foot ``contact`` (a current while the tarsus touches the ground);
* ``feet``: the foot rule: a tarsus sticks when its ``neuron`` is above ``stick_above`` (and, with
  ``contact: touching``, the tarsus touches the ground) and is released when the neuron falls
  below ``release_below``.

The generated file holds, per joint, the attachment points of flexor and extensor (parent and
child link frames), their computed Hill parameters (T_max, l_width, y_off, ...) and the passive
element (k_pass, c_pass, x_rest). Each Hill parameter of a muscle is resolved as: the muscle's
own entry (generated file or mapping; giving a computed parameter again in the mapping is an
error, so nobody edits computed numbers by hand), else ``muscle_defaults``; a parameter found
nowhere is an error.

Every problem is an :class:`~sns_compiler.errors.SNSError` at file:line:col.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..errors import ErrorCollector, Loc, SNSError, did_you_mean
from ..units import UnitError, parse_quantity
from ..validation import validate
from ..yamlio import Marks, load_yaml
from .muscles import MuscleSet, PassiveSet, geometry_from_points
from .units import canonical_to_body
from .urdf_model import URDFModel, load_urdf

Q = str  # a quantity string with units, e.g. "45 N/m"

HILL = ("k_se", "k_pe", "b", "l_width", "T_max", "S_m", "x_off", "y_off", "rest_length")
#: dimension name of each Hill parameter (sns_compiler.units) and whether it is a body quantity
HILL_DIM = {
    "k_se": "stiffness",
    "k_pe": "stiffness",
    "b": "damping",
    "l_width": "length",
    "T_max": "force",
    "S_m": "per_voltage",
    "x_off": "voltage",
    "y_off": "force",
    "rest_length": "length",
}
NEURAL = {"voltage", "per_voltage"}
#: bounds on the time section: a larger physics step is not stable for any insect-scale body,
#: and more neural steps per physics step than this is a typing error, not a model
MAX_PHYSICS_STEP_MS = 10.0
MAX_SUBSTEPS = 10_000


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class HillParams(_Model):
    k_se: Q | None = None
    k_pe: Q | None = None
    b: Q | None = None
    l_width: Q | None = None
    T_max: Q | None = None
    S_m: Q | None = None
    x_off: Q | None = None
    y_off: Q | None = None
    rest_length: Q | None = None


class GenMuscle(HillParams):
    parent_point: list[Q] = Field(min_length=3, max_length=3)
    child_point: list[Q] = Field(min_length=3, max_length=3)


class GenPassive(_Model):
    k_pass: Q
    c_pass: Q
    x_rest: Q


class GenJoint(_Model):
    flexor: GenMuscle
    extensor: GenMuscle
    passive: GenPassive


class GeneratedParams(_Model):
    generated_by: str | None = None
    joints: dict[str, GenJoint]


class MapMuscle(HillParams):
    motor_neuron: str | None = None


class MapJoint(_Model):
    flexor: MapMuscle = Field(default_factory=MapMuscle)
    extensor: MapMuscle = Field(default_factory=MapMuscle)


class TimeCfg(_Model):
    physics: Q
    neural: Q
    solver_iterations: int = Field(default=30, ge=1, le=1000)
    engine_substeps: int = Field(default=1, ge=1, le=100)


class WorldCfg(_Model):
    friction: float = Field(default=1.0, ge=0.0)
    foot_max_force: Q = "0.02 N"
    gravity: Q = "9.81 m/s^2"


class StopCfg(_Model):
    """When a closed-loop run is stopped as failed (the body flipped or fell through)."""

    max_tilt: Q = "60 deg"
    height: list[Q] = Field(default=["0.3 cm", "4 cm"], min_length=2, max_length=2)


class Sensor(_Model):
    neuron: str
    joint_angle: str | None = None
    load: str | None = None
    contact: str | None = None
    gain: Q | None = None
    offset: Q | None = None
    range: list[Q] | None = Field(default=None, min_length=2, max_length=2)
    current: Q | None = None

    @model_validator(mode="after")
    def _one_kind(self):
        kinds = [k for k in ("joint_angle", "load", "contact") if getattr(self, k) is not None]
        if len(kinds) != 1:
            raise ValueError(
                f"sensor of '{self.neuron}' has {len(kinds)} of joint_angle, load, "
                "contact; expected exactly one"
            )
        kind = kinds[0]
        if kind == "joint_angle":
            if (self.gain is None) == (self.range is None):
                raise ValueError(
                    "a joint_angle sensor needs either 'gain' (with optional "
                    "'offset') or 'range' with 'current'"
                )
            if self.range is not None and self.current is None:
                raise ValueError("a joint_angle sensor with 'range' needs 'current'")
        elif kind == "load":
            if self.gain is None:
                raise ValueError("a load sensor needs 'gain' (current per force, e.g. '1 nA/mN')")
        elif self.current is None:
            raise ValueError("a contact sensor needs 'current'")
        return self


class FootRule(_Model):
    link: str
    neuron: str | None = None
    stick_above: Q | None = None
    release_below: Q | None = None
    contact: Literal["touching", "any"] = "touching"


class MappingFile(_Model):
    body: str
    import_: str | None = Field(default=None, alias="import")
    time: TimeCfg
    world: WorldCfg = Field(default_factory=WorldCfg)
    stop: StopCfg = Field(default_factory=StopCfg)
    motor_rest: Q = "-60 mV"
    muscle_defaults: HillParams = Field(default_factory=HillParams)
    joints: dict[str, MapJoint] = Field(default_factory=dict)
    sensors: list[Sensor] = Field(default_factory=list)
    feet: dict[str, FootRule] = Field(default_factory=dict)


# ---- resolved (body units) -------------------------------------------------------------------
@dataclass
class ResolvedMuscle:
    name: str  # "<joint>.flexor"
    joint: str
    role: str
    parent_point: np.ndarray  # cm, parent link frame
    child_point: np.ndarray  # cm, child link frame
    params: dict[str, float]  # body units (dyn, cm, s) and mV, 1/mV
    motor_neuron: str | None
    loc: Loc | None = None


@dataclass
class ResolvedSensor:
    kind: str  # joint_angle | load | contact
    neuron: str
    target: str  # joint or foot name
    A: float = 0.0  # nA per rad (angle) or nA per dyn (load)
    B: float = 0.0  # nA
    lo: float = -math.inf  # clip of the input (angle range)
    hi: float = math.inf
    current: float = 0.0  # nA (contact)
    loc: Loc | None = None


@dataclass
class ResolvedFoot:
    name: str
    link: str
    neuron: str | None
    stick_above: float | None  # mV
    release_below: float | None  # mV
    contact: str
    loc: Loc | None = None


@dataclass
class Mapping:
    file: str
    urdf: Path
    model: URDFModel
    dt_physics: float  # s
    dt_neural: float  # ms
    substeps: int  # neural steps per physics step
    friction: float
    solver_iterations: int
    engine_substeps: int  # PyBullet substeps per physics step
    max_tilt: float  # rad: |roll| or |pitch| beyond it stops a run as failed
    height_band: tuple[float, float]  # cm: thorax COM height outside it stops a run as failed
    foot_max_force: float  # dyn
    gravity: float  # cm/s²
    motor_rest: float  # mV
    joints: list[str]  # actuated joints (URDF order)
    muscles: list[ResolvedMuscle]
    passive: dict[str, dict[str, float]]  # per joint: k_pass, c_pass (body units), x_rest (cm)
    sensors: list[ResolvedSensor]
    feet: list[ResolvedFoot]
    neuron_locs: dict[str, Loc] = field(default_factory=dict)

    # ---- building ------------------------------------------------------------------------------
    def muscle_set(self) -> MuscleSet:
        idx = {j: i for i, j in enumerate(self.joints)}
        prs, crs, axs, joint = [], [], [], []
        par: dict[str, list[float]] = {f: [] for f in MuscleSet.FIELDS}
        for m in self.muscles:
            J = self.model.joints[m.joint]
            pr, cr0, ax = geometry_from_points(J.xyz, J.rot, J.axis, m.parent_point, m.child_point)
            prs.append(pr)
            crs.append(cr0)
            axs.append(ax)
            joint.append(idx[m.joint])
            for f in MuscleSet.FIELDS:
                if f == "L_rest":
                    rest = m.params.get("rest_length")
                    par[f].append(float(np.linalg.norm(cr0 - pr)) if rest is None else rest)
                else:
                    par[f].append(m.params[f])
        return MuscleSet([m.name for m in self.muscles], joint, prs, crs, axs, **par)

    def passive_set(self) -> PassiveSet:
        idx = {j: i for i, j in enumerate(self.joints)}
        flex = {m.joint: m for m in self.muscles if m.role == "flexor"}
        rows = []
        for j in self.joints:
            m = flex[j]
            J = self.model.joints[j]
            pr, cr0, ax = geometry_from_points(J.xyz, J.rot, J.axis, m.parent_point, m.child_point)
            p = self.passive[j]
            rows.append((idx[j], pr, cr0, ax, p["k_pass"], p["c_pass"], p["x_rest"]))
        cols = list(zip(*rows))
        return PassiveSet(*cols)

    def world_settings(self, fixed_base: bool = False, base_height: float | None = None):
        from .world import WorldSettings

        return WorldSettings(
            dt=self.dt_physics,
            solver_iterations=self.solver_iterations,
            engine_substeps=self.engine_substeps,
            friction=self.friction,
            gravity=self.gravity,
            foot_max_force=self.foot_max_force,
            fixed_base=fixed_base,
            base_height=base_height,
        )

    def build_body(self, fixed_base: bool = False, base_height: float | None = None):
        """A :class:`~sns_compiler.body.world.MusculoskeletalBody` for this mapping.

        ``fixed_base=True`` holds the thorax fixed in the air (a rig for single legs);
        ``base_height`` (cm) places the base link frame (default: feet on the ground).
        """
        from .world import BodyWorld, MusculoskeletalBody

        feet = {f.name: f.link for f in self.feet} or None
        world = BodyWorld(self.model, self.world_settings(fixed_base, base_height), feet=feet)
        if world.joints != self.joints:
            raise SNSError.at(
                Loc(self.file), "actuated joints differ from the body's", "every revolute joint of the URDF"
            )
        return MusculoskeletalBody(world, self.muscle_set(), self.passive_set())


# ---- loading ---------------------------------------------------------------------------------
def _quantity(text: Any, dim: str, loc: Loc, what: str) -> float:
    """Parse a quantity and return it in canonical units; SNSError at ``loc`` if bad."""
    try:
        q = parse_quantity(text, dim)
    except UnitError as exc:
        raise SNSError.at(loc, f"'{what}': {exc.message}", f"a {dim.replace('_', ' ')} quantity") from None
    return q.value


def _to_body(value: float, dim: str) -> float:
    if dim in NEURAL:
        return value
    return canonical_to_body(value, dim)


def load_mapping(path: str | Path) -> Mapping:
    """Load, validate and resolve a mapping file and its imported parameter file."""
    path = Path(path)
    data, marks = load_yaml(path)
    if not isinstance(data, dict):
        raise SNSError.at(
            marks.loc(()),
            "a mapping file must be a YAML mapping",
            "keys body, import, time, joints, sensors, feet",
        )
    mf = validate(MappingFile, data, marks)
    file = str(path)
    base = path.parent
    err = ErrorCollector()

    urdf_path = base / mf.body
    if not urdf_path.is_file():
        raise SNSError.at(
            marks.loc(("body",)),
            f"URDF '{mf.body}' not found (looked in {urdf_path})",
            "a path relative to the mapping file",
        )
    model = load_urdf(urdf_path)
    actuated = [n for n in model.movable_joints if model.joints[n].type == "revolute"]

    gen: GeneratedParams | None = None
    gmarks: Marks | None = None
    if mf.import_ is not None:
        gpath = base / mf.import_
        if not gpath.is_file():
            raise SNSError.at(
                marks.loc(("import",)),
                f"imported file '{mf.import_}' not found",
                "a parameter file relative to the mapping file",
            )
        gdata, gmarks = load_yaml(gpath)
        gen = validate(GeneratedParams, gdata, gmarks)

    # time steps
    tm = mf.time
    dtp = _quantity(tm.physics, "time", marks.loc(("time", "physics")), "time.physics")
    dtn = _quantity(tm.neural, "time", marks.loc(("time", "neural")), "time.neural")
    if not (0 < dtp <= MAX_PHYSICS_STEP_MS):
        raise SNSError.at(marks.loc(("time", "physics")), f"physics step {tm.physics} is out of range",
                          f"0 < physics <= {MAX_PHYSICS_STEP_MS:g} ms")
    if not dtn > 0:
        raise SNSError.at(marks.loc(("time", "neural")), f"neural step {tm.neural} is not positive",
                          "neural > 0")
    ratio = dtp / dtn
    k = int(round(ratio)) if ratio < 1e12 else 0
    if k < 1 or abs(ratio - k) > 1e-9 * max(1.0, ratio):
        raise SNSError.at(
            marks.loc(("time", "neural")),
            f"neural step {tm.neural} does not divide the physics step "
            f"{tm.physics} (ratio {ratio:g})",
            "physics = k·neural with k an integer >= 1",
        )
    if k > MAX_SUBSTEPS:
        raise SNSError.at(
            marks.loc(("time", "neural")),
            f"neural step {tm.neural} gives {k} neural steps per physics step",
            f"at most {MAX_SUBSTEPS}",
        )

    stop = mf.stop
    max_tilt = _quantity(stop.max_tilt, "angle", marks.loc(("stop", "max_tilt")), "stop.max_tilt")
    h_lo, h_hi = (
        _quantity(v, "length", marks.loc(("stop", "height", i)), "stop.height")
        for i, v in enumerate(stop.height)
    )
    if not (0 < max_tilt <= math.pi):
        err.add(marks.loc(("stop", "max_tilt")), f"max_tilt {stop.max_tilt} is out of range",
                "0 < max_tilt <= 180 deg")
    if not (h_lo < h_hi):
        err.add(marks.loc(("stop", "height")), f"height band {stop.height} is empty",
                "[lower, upper] with lower < upper")

    w = mf.world
    foot_cap = _to_body(
        _quantity(w.foot_max_force, "force", marks.loc(("world", "foot_max_force")), "world.foot_max_force"),
        "force",
    )
    if not foot_cap > 0:
        err.add(marks.loc(("world", "foot_max_force")), f"foot_max_force {w.foot_max_force} is not positive",
                "a force > 0 (the stick constraint's cap per axis)")
    gravity = _to_body(
        _quantity(w.gravity, "acceleration", marks.loc(("world", "gravity")), "world.gravity"), "acceleration"
    )
    motor_rest = _quantity(mf.motor_rest, "voltage", marks.loc(("motor_rest",)), "motor_rest")

    # joints
    for name in mf.joints:
        if name not in model.joints or name not in actuated:
            err.add(
                marks.loc(("joints", name), key=True),
                f"unknown actuated joint '{name}'{did_you_mean(name, actuated)}",
                f"a revolute joint of {mf.body}",
            )
    gen_joints = gen.joints if gen is not None else {}
    if gen is not None:
        for name in gen_joints:
            if name not in actuated:
                err.add(
                    gmarks.loc(("joints", name), key=True),
                    f"unknown actuated joint '{name}'{did_you_mean(name, actuated)}",
                    f"a revolute joint of {mf.body}",
                )
    missing = [j for j in actuated if j not in gen_joints]
    if missing:
        where = marks.loc(("import",)) if mf.import_ else marks.loc((), key=False)
        err.add(
            where,
            f"no attachment points and passive parameters for {len(missing)} "
            f"joint(s): {', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''}",
            "an entry per actuated joint in the imported parameter file",
        )
    err.raise_if_any()

    muscles: list[ResolvedMuscle] = []
    passive: dict[str, dict[str, float]] = {}
    neuron_locs: dict[str, Loc] = {}
    defaults = mf.muscle_defaults
    default_vals: dict[str, float | None] = {}
    for f in HILL:
        dv = getattr(defaults, f)
        if dv is None:
            default_vals[f] = None
            continue
        try:
            default_vals[f] = _to_body(
                _quantity(dv, HILL_DIM[f], marks.loc(("muscle_defaults", f)), f), HILL_DIM[f]
            )
        except SNSError as exc:
            err.extend(exc)
            default_vals[f] = math.nan
    nowhere: dict[str, list[str]] = {}
    for j in actuated:
        gj = gen_joints[j]
        mj = mf.joints.get(j, MapJoint())
        for role in ("flexor", "extensor"):
            gm: GenMuscle = getattr(gj, role)
            mm: MapMuscle = getattr(mj, role)
            params: dict[str, float] = {}
            for f in HILL:
                gv, mv = getattr(gm, f), getattr(mm, f)
                if gv is not None and mv is not None:
                    g_loc = gmarks.loc(("joints", j, role, f))
                    err.add(
                        marks.loc(("joints", j, role, f), key=True),
                        f"'{f}' of {j}.{role} is a computed parameter (given in "
                        f"{g_loc}); it must not be set by hand",
                        "the value only in the generated file",
                    )
                    continue
                if gv is not None:
                    text, loc = gv, gmarks.loc(("joints", j, role, f))
                elif mv is not None:
                    text, loc = mv, marks.loc(("joints", j, role, f))
                elif default_vals[f] is not None:
                    params[f] = default_vals[f]
                    continue
                elif f == "rest_length":
                    continue
                else:
                    nowhere.setdefault(f, []).append(f"{j}.{role}")
                    continue
                try:
                    params[f] = _to_body(_quantity(text, HILL_DIM[f], loc, f), HILL_DIM[f])
                except SNSError as exc:
                    err.extend(exc)
            pts = []
            for key in ("parent_point", "child_point"):
                vals = []
                for i, t in enumerate(getattr(gm, key)):
                    loc = gmarks.loc(("joints", j, role, key, i))
                    try:
                        vals.append(_to_body(_quantity(t, "length", loc, key), "length"))
                    except SNSError as exc:
                        err.extend(exc)
                        vals.append(0.0)
                pts.append(np.array(vals))
            for f in ("k_se", "k_pe", "b", "l_width", "rest_length"):
                if f in params and not params[f] > 0:
                    err.add(
                        _param_loc(f, j, role, gm, mm, gmarks, marks),
                        f"'{f}' of {j}.{role} is {params[f]:g} (body units)",
                        "> 0",
                    )
            for f in ("T_max", "S_m"):
                if f in params and not params[f] >= 0:
                    err.add(
                        _param_loc(f, j, role, gm, mm, gmarks, marks),
                        f"'{f}' of {j}.{role} is {params[f]:g} (body units): negative",
                        ">= 0 (a muscle pulls; its tension rises with the motor-neuron voltage)",
                    )
            if len(pts) == 2 and np.all(np.isfinite(pts[0])) and j in model.joints:
                J = model.joints[j]
                pr, cr0, _ = geometry_from_points(J.xyz, J.rot, J.axis, pts[0], pts[1])
                if float(np.linalg.norm(cr0 - pr)) < 1e-9:
                    err.add(gmarks.loc(("joints", j, role, "child_point")),
                            f"{j}.{role}: the attachment points coincide (a muscle of length 0)",
                            "distinct parent and child attachment points")
            if mm.motor_neuron is not None:
                neuron_locs.setdefault(mm.motor_neuron, marks.loc(("joints", j, role, "motor_neuron")))
            muscles.append(
                ResolvedMuscle(
                    f"{j}.{role}",
                    j,
                    role,
                    pts[0],
                    pts[1],
                    params,
                    mm.motor_neuron,
                    marks.loc(("joints", j, role)) if j in mf.joints else gmarks.loc(("joints", j, role)),
                )
            )
        gp = gj.passive
        pv = {}
        for f, dim in (("k_pass", "stiffness"), ("c_pass", "damping"), ("x_rest", "length")):
            loc = gmarks.loc(("joints", j, "passive", f))
            try:
                pv[f] = _to_body(_quantity(getattr(gp, f), dim, loc, f), dim)
                if f != "x_rest" and not pv[f] >= 0:
                    err.add(loc, f"'{f}' of {j} is negative", ">= 0")
                if f == "x_rest" and not pv[f] > 0:
                    err.add(loc, f"'x_rest' of {j} is {pv[f]:g} cm", "a rest length > 0")
            except SNSError as exc:
                err.extend(exc)
        passive[j] = pv
    for f, names in nowhere.items():
        err.add(
            marks.loc(("muscle_defaults",)) if "muscle_defaults" in data else marks.loc(()),
            f"Hill parameter '{f}' is given nowhere for {len(names)} muscle(s) "
            f"({', '.join(names[:3])}{' ...' if len(names) > 3 else ''})",
            f"'{f}' in muscle_defaults, the muscle's entry or the generated file",
        )
    err.raise_if_any()

    # feet
    feet: list[ResolvedFoot] = []
    foot_of_link: dict[str, str] = {}
    for name, fr in mf.feet.items():
        if fr.link not in model.links:
            err.add(
                marks.loc(("feet", name, "link")),
                f"unknown link '{fr.link}'{did_you_mean(fr.link, model.links)}",
                f"a link of {mf.body}",
            )
            continue
        if fr.link == model.root:
            err.add(
                marks.loc(("feet", name, "link")),
                f"foot '{name}' names the base link '{fr.link}'",
                "a leg's distal link (a foot is a link below the base, e.g. '<leg>_tarsus')",
            )
            continue
        if fr.link in foot_of_link:
            err.add(
                marks.loc(("feet", name, "link")),
                f"feet '{foot_of_link[fr.link]}' and '{name}' name the same link '{fr.link}'",
                "one foot per link",
            )
            continue
        foot_of_link[fr.link] = name
        sa = rb = None
        if fr.neuron is not None:
            if fr.stick_above is None or fr.release_below is None:
                err.add(
                    marks.loc(("feet", name)),
                    f"foot '{name}' has a neuron but not both 'stick_above' and 'release_below'",
                    "both thresholds",
                )
                continue
            sa = _quantity(fr.stick_above, "voltage", marks.loc(("feet", name, "stick_above")), "stick_above")
            rb = _quantity(
                fr.release_below, "voltage", marks.loc(("feet", name, "release_below")), "release_below"
            )
            if rb > sa:
                err.add(
                    marks.loc(("feet", name, "release_below")),
                    f"release_below {fr.release_below} is above stick_above {fr.stick_above}",
                    "release_below <= stick_above",
                )
            neuron_locs.setdefault(fr.neuron, marks.loc(("feet", name, "neuron")))
        feet.append(ResolvedFoot(name, fr.link, fr.neuron, sa, rb, fr.contact, marks.loc(("feet", name))))
    foot_names = [f.name for f in feet]

    sensors: list[ResolvedSensor] = []
    for i, s in enumerate(mf.sensors):
        base_path = ("sensors", i)
        loc = marks.loc(base_path)
        neuron_locs.setdefault(s.neuron, marks.loc(base_path + ("neuron",)))
        try:
            if s.joint_angle is not None:
                if s.joint_angle not in actuated:
                    raise SNSError.at(
                        marks.loc(base_path + ("joint_angle",)),
                        f"unknown joint '{s.joint_angle}'{did_you_mean(s.joint_angle, actuated)}",
                        f"an actuated joint of {mf.body}",
                    )
                if s.gain is not None:
                    A = _quantity(s.gain, "current", marks.loc(base_path + ("gain",)), "gain")
                    B = (
                        0.0
                        if s.offset is None
                        else _quantity(s.offset, "current", marks.loc(base_path + ("offset",)), "offset")
                    )
                    sensors.append(ResolvedSensor("joint_angle", s.neuron, s.joint_angle, A, B, loc=loc))
                else:
                    lo = _quantity(s.range[0], "angle", marks.loc(base_path + ("range", 0)), "range")
                    hi = _quantity(s.range[1], "angle", marks.loc(base_path + ("range", 1)), "range")
                    if not hi > lo:
                        raise SNSError.at(
                            marks.loc(base_path + ("range",)),
                            f"empty angle range {s.range}",
                            "[low, high], low < high",
                        )
                    R = _quantity(s.current, "current", marks.loc(base_path + ("current",)), "current")
                    A = R / (hi - lo)
                    sensors.append(
                        ResolvedSensor("joint_angle", s.neuron, s.joint_angle, A, -A * lo, lo, hi, loc=loc)
                    )
            else:
                foot = s.load if s.load is not None else s.contact
                key = "load" if s.load is not None else "contact"
                if foot not in foot_names:
                    raise SNSError.at(
                        marks.loc(base_path + (key,)),
                        f"unknown foot '{foot}'{did_you_mean(foot, foot_names)}",
                        "a foot named under 'feet'",
                    )
                if key == "load":
                    gloc = marks.loc(base_path + ("gain",))
                    try:
                        q = parse_quantity(s.gain)
                    except UnitError as exc:
                        raise SNSError.at(
                            gloc, f"'gain': {exc.message}", "a current per force, e.g. '1 nA/mN'"
                        ) from None
                    want = parse_quantity("1 nA/N").dim
                    if q.dim != want:
                        raise SNSError.at(
                            gloc,
                            f"'gain': '{s.gain}' is not a current per force",
                            "a current per force, e.g. '1 nA/mN'",
                        )
                    A = q.value / canonical_to_body(1.0, "force")  # nA per dyn
                    B = (
                        0.0
                        if s.offset is None
                        else _quantity(s.offset, "current", marks.loc(base_path + ("offset",)), "offset")
                    )
                    sensors.append(ResolvedSensor("load", s.neuron, foot, A, B, loc=loc))
                else:
                    c = _quantity(s.current, "current", marks.loc(base_path + ("current",)), "current")
                    sensors.append(ResolvedSensor("contact", s.neuron, foot, current=c, loc=loc))
        except SNSError as exc:
            err.extend(exc)
    err.raise_if_any()

    return Mapping(
        file=file,
        urdf=urdf_path,
        model=model,
        dt_physics=dtp * 1e-3,
        dt_neural=dtn,
        substeps=k,
        friction=w.friction,
        solver_iterations=tm.solver_iterations,
        engine_substeps=tm.engine_substeps,
        max_tilt=max_tilt,
        height_band=(_to_body(h_lo, "length"), _to_body(h_hi, "length")),
        foot_max_force=foot_cap,
        gravity=gravity,
        motor_rest=motor_rest,
        joints=actuated,
        muscles=muscles,
        passive=passive,
        sensors=sensors,
        feet=feet,
        neuron_locs=neuron_locs,
    )


def _param_loc(f, j, role, gm, mm, gmarks, marks) -> Loc:
    if getattr(gm, f) is not None:
        return gmarks.loc(("joints", j, role, f))
    if getattr(mm, f) is not None:
        return marks.loc(("joints", j, role, f))
    return marks.loc(("muscle_defaults", f))
