"""The muscle and joint mapping file: binds a network to a body.

A mapping (YAML, e.g. ``bodies/simroach2/simroach2.yaml``) names the URDF, imports the file of
computed parameters (``import: generated/params.yaml``, written by the design tools) and adds:

* ``time``: ``physics`` and ``neural`` steps and the solver's ``solver_iterations``; the neural
  step must divide the physics step (``physics = k·neural``, k an integer): k neural steps run
  per physics step, with sensor currents and motor-neuron voltages held over the physics step
  (as AnimatLab does); ``engine`` picks the physics engine (``pybullet``, the default, or
  ``mujoco``, the optional backend of :mod:`sns_compiler.body.mujoco_world`);
* ``world``: friction, the sticky-foot force cap, gravity;
* ``mujoco`` (with ``engine: mujoco`` only): the MuJoCo engine's ``joint_damping`` (``kernel`` or
  ``mujoco``), ``foot_solimp``, ``contact_solimp`` and ``timeconst`` (:class:`MujocoCfg`);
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

Every problem is an :class:`sns_compiler.errors.SNSError` at file:line:col. The loader has one
resolver per section (time, stop, world, joints, muscles, passive elements, feet, sensors); they
share one :class:`sns_compiler.errors.ErrorCollector`, so a file's problems are reported
together, each once (a value that fails is not reported again by the checks that use it).
Inside, every time is in ms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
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
"""Names of the Hill muscle parameters a mapping or its generated file can give."""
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
"""Dimension (a name of ``sns_compiler.units``) of each Hill parameter."""
NEURAL = {"voltage", "per_voltage"}
"""Dimensions kept in neural units (mV, 1/mV) and not converted to body units."""
#: bounds on the time section: a larger physics step is not stable for any insect-scale body,
#: and more neural steps per physics step than this is a typing error, not a model
MAX_PHYSICS_STEP_MS = 10.0
"""Largest physics step [ms] a mapping may set."""
MAX_SUBSTEPS = 10_000
"""Most neural steps per physics step a mapping may set."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class HillParams(_Model):
    """Hill muscle parameters as written (quantity strings with units; None: not given here).

    k_se, k_pe: series and parallel stiffness; b: damping; l_width: width of the length-tension
    curve; T_max: largest active tension; S_m [1/mV], x_off [mV]: slope and midpoint of the
    sigmoid from motor-neuron voltage to tension; y_off: tension offset; rest_length: the
    muscle's rest length (default: its length at joint angle 0). See
    ``sns_compiler.body.muscles`` for the equations.
    """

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
    """One muscle in the generated parameter file: its computed Hill parameters and attachment
    points, ``parent_point`` in the parent link frame and ``child_point`` in the child link frame
    (three lengths each)."""

    parent_point: list[Q] = Field(min_length=3, max_length=3)
    child_point: list[Q] = Field(min_length=3, max_length=3)


class GenPassive(_Model):
    """The passive spring-damper of one joint in the generated file: stiffness ``k_pass``,
    damping ``c_pass`` and spring rest length ``x_rest``, along the flexor's line."""

    k_pass: Q
    c_pass: Q
    x_rest: Q


class GenJoint(_Model):
    """One actuated joint in the generated file: its flexor, extensor and passive element."""

    flexor: GenMuscle
    extensor: GenMuscle
    passive: GenPassive


class GeneratedParams(_Model):
    """The imported file of computed parameters (written by the design tools): per actuated
    joint its muscles and passive element, and the tool that wrote it."""

    generated_by: str | None = None
    joints: dict[str, GenJoint]


class MapMuscle(HillParams):
    """One muscle in the mapping: the motor neuron that drives it (None: held at
    ``motor_rest``) and any Hill parameter the generated file does not compute."""

    motor_neuron: str | None = None


class MapJoint(_Model):
    """The entry of one actuated joint under ``joints``: its flexor and extensor."""

    flexor: MapMuscle = Field(default_factory=MapMuscle)
    extensor: MapMuscle = Field(default_factory=MapMuscle)


class TimeCfg(_Model):
    """The ``time`` section: the physics step and the neural step (quantity strings; the neural
    step must divide the physics step), the solver's iterations per step and PyBullet's substeps
    per physics step, and the physics engine (``pybullet``, the default, or ``mujoco``: the
    optional MuJoCo backend, :mod:`sns_compiler.body.mujoco_world`)."""

    physics: Q
    neural: Q
    solver_iterations: int = Field(default=30, ge=1, le=1000)
    engine_substeps: int = Field(default=1, ge=1, le=100)
    engine: Literal["pybullet", "mujoco"] = "pybullet"


class MujocoCfg(_Model):
    """The ``mujoco`` section (with ``time.engine: mujoco`` only): the MuJoCo engine's own
    settings (sns_compiler.body.mujoco_world.MujocoSettings, docs/closed-loop.md, "The MuJoCo
    engine"). ``joint_damping: mujoco`` lets MuJoCo integrate the passive damping implicitly in
    its constrained solve (stable at 1 ms) instead of the project's implicit damper torque;
    ``foot_solimp`` is the foot constraints' impedance (0.9999 near-hard, as PyBullet's; 0.95,
    MuJoCo's default, soft: the walking network needs it at 0.5 ms)."""

    joint_damping: Literal["kernel", "mujoco"] = "kernel"
    foot_solimp: float = Field(default=0.9999, gt=0.0, lt=1.0)
    contact_solimp: float = Field(default=0.9999, gt=0.0, lt=1.0)
    timeconst: Q = "2 ms"


class WorldCfg(_Model):
    """The ``world`` section: the ground's friction coefficient, the largest force a sticky foot
    holds (per axis) and gravity."""

    friction: float = Field(default=1.0, ge=0.0)
    foot_max_force: Q = "0.02 N"
    gravity: Q = "9.81 m/s^2"


class StopCfg(_Model):
    """When a closed-loop run is stopped as failed (the body flipped or fell through)."""

    max_tilt: Q = "60 deg"
    height: list[Q] = Field(default=["0.3 cm", "4 cm"], min_length=2, max_length=2)


class Sensor(_Model):
    """One entry of ``sensors``: the neuron it injects current into and exactly one source.

    ``joint_angle`` (a joint): I = gain·θ + offset, or ``range`` [low, high] mapped linearly to
    0..``current`` (θ clipped to the range); ``load`` (a foot): I = gain·F + offset with F the
    vertical force the foot carries and gain a current per force; ``contact`` (a foot):
    ``current`` while the foot touches the ground.
    """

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
    """One entry of ``feet``: the foot's link and its sticky-foot rule.

    The foot sticks when ``neuron`` rises above ``stick_above`` (with ``contact: touching``,
    only while the link touches the ground) and is released when the neuron falls below
    ``release_below``; without a neuron the foot never sticks.
    """

    link: str
    neuron: str | None = None
    stick_above: Q | None = None
    release_below: Q | None = None
    contact: Literal["touching", "any"] = "touching"


class MappingFile(_Model):
    """A mapping file as written (see the module docstring for its sections); ``body`` is the
    URDF path and ``import`` the generated parameter file, both relative to the mapping."""

    body: str
    import_: str | None = Field(default=None, alias="import")
    time: TimeCfg
    world: WorldCfg = Field(default_factory=WorldCfg)
    mujoco: MujocoCfg | None = None
    stop: StopCfg = Field(default_factory=StopCfg)
    motor_rest: Q = "-60 mV"
    muscle_defaults: HillParams = Field(default_factory=HillParams)
    joints: dict[str, MapJoint] = Field(default_factory=dict)
    sensors: list[Sensor] = Field(default_factory=list)
    feet: dict[str, FootRule] = Field(default_factory=dict)


# ---- resolved (body units) -------------------------------------------------------------------
@dataclass
class ResolvedMuscle:
    """One muscle of a loaded mapping, every parameter resolved.

    Attributes:
        name: ``<joint>.flexor`` or ``<joint>.extensor``.
        joint: the actuated joint it spans.
        role: ``flexor`` or ``extensor``.
        parent_point: attachment point [cm] in the parent link frame.
        child_point: attachment point [cm] in the child link frame.
        params: Hill parameters in body units (dyn, cm, s), x_off in mV and S_m in 1/mV.
        motor_neuron: the neuron that drives it, or None (held at ``motor_rest``).
        loc: where it is written (mapping entry, else generated file).
    """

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
    """One sensor of a loaded mapping: I = A·x + B with x clipped to [lo, hi], or ``current``.

    Attributes:
        kind: ``joint_angle``, ``load`` or ``contact``.
        neuron: the neuron it injects current into.
        target: the joint (angle) or foot (load, contact) it reads.
        A: gain, nA/rad (angle) or nA/dyn (load).
        B: offset [nA].
        lo: lower clip of the input (rad; the angle range), -inf when unbounded.
        hi: upper clip of the input, +inf when unbounded.
        current: current [nA] while the foot touches the ground (contact).
        loc: where it is written.
    """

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
    """One foot of a loaded mapping and its stick rule.

    Attributes:
        name: the foot's name under ``feet``.
        link: its URDF link.
        neuron: the neuron that makes it stick, or None (it never sticks).
        stick_above: it sticks when the neuron rises above this [mV].
        release_below: it is released when the neuron falls below this [mV].
        contact: ``touching`` (sticks only on the ground) or ``any``.
        loc: where it is written.
    """

    name: str
    link: str
    neuron: str | None
    stick_above: float | None  # mV
    release_below: float | None  # mV
    contact: str
    loc: Loc | None = None


@dataclass
class Mapping:
    """A resolved mapping: the body, its muscles, sensors and feet, in body units (cm, g, s,
    dyn) and mV, nA; every time step in ms (``dt_physics_ms``, ``dt_neural``; PyBullet's step
    in s is formed where the world is built, :meth:`world_settings`).

    Attributes:
        file: the mapping file's path as given.
        urdf: the URDF file.
        model: the parsed URDF.
        dt_physics_ms: physics step [ms].
        dt_neural: neural step [ms].
        substeps: neural steps per physics step.
        friction: ground friction coefficient.
        solver_iterations: PyBullet solver iterations per step.
        engine_substeps: PyBullet substeps per physics step.
        max_tilt: |roll| or |pitch| [rad] beyond which a run is stopped as failed.
        height_band: (low, high) thorax COM height [cm]; outside it a run is stopped as failed.
        foot_max_force: sticky-foot force cap [dyn] per axis.
        gravity: gravity [cm/s²].
        motor_rest: motor-neuron voltage [mV] of muscles bound to no neuron.
        joints: the actuated (revolute) joints, in URDF order.
        muscles: flexor and extensor of every actuated joint.
        passive: joint → ``k_pass`` [dyn/cm], ``c_pass`` [dyn·s/cm], ``x_rest`` [cm].
        sensors: the sensors, in file order.
        feet: the feet and their stick rules.
        neuron_locs: every neuron the mapping names → where it is first named (to report a
            name the network lacks).
        engine: the physics engine, ``"pybullet"`` or ``"mujoco"`` (``time.engine``).
    """

    file: str
    urdf: Path
    model: URDFModel
    dt_physics_ms: float  # ms: physics step
    dt_neural: float  # ms: neural step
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
    engine: str = "pybullet"  # physics engine: "pybullet" or "mujoco" (time.engine)
    #: MujocoSettings fields from the ``mujoco`` section (engine: mujoco only; s for timeconst)
    mujoco: dict[str, Any] = field(default_factory=dict)

    # ---- building ------------------------------------------------------------------------------
    def muscle_set(self) -> MuscleSet:
        """The muscles as arrays for the muscle kernels (body units), in mapping order; a muscle
        with no ``rest_length`` rests at its length at joint angle 0."""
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
        """The passive spring-dampers, one per actuated joint on its flexor's line (body units)."""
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

    def on_engine(self, engine: str) -> Mapping:
        """This mapping on the physics engine ``engine`` (``"pybullet"`` or ``"mujoco"``), with
        the settings that engine needs at this physics step: PyBullet two engine substeps (with
        one, stance legs lose their propulsion at 0.5 ms; docs/closed-loop.md, "Fidelity"),
        MuJoCo one and its own defaults (no ``mujoco`` section). The mapping itself if it is on
        ``engine`` already. For comparing engines on one body (tests, benchmarks/body.py)."""
        if engine == self.engine:
            return self
        if engine == "pybullet":
            return replace(self, engine="pybullet", engine_substeps=2, mujoco={})
        if engine == "mujoco":
            return replace(self, engine="mujoco", engine_substeps=1, mujoco={})
        raise ValueError(f"unknown engine {engine!r}: 'pybullet' or 'mujoco'")

    def world_settings(self, fixed_base: bool = False, base_height: float | None = None):
        """The settings of the PyBullet world for this mapping (its step in s, CGS units).

        Args:
            fixed_base: hold the base link fixed in the air.
            base_height: height [cm] of the base link frame (None: feet on the ground).

        Returns:
            A ``sns_compiler.body.world.WorldSettings``; with ``engine: mujoco`` a
            ``sns_compiler.body.mujoco_world.MujocoSettings`` (the same fields and MuJoCo's).
        """
        from .world import WorldSettings

        cls = WorldSettings
        if self.engine == "mujoco":
            from .mujoco_world import MujocoSettings

            cls = MujocoSettings
            extra = dict(self.mujoco)
        else:
            extra = {}
        return cls(
            **extra,
            dt=self.dt_physics_ms * 1e-3,  # PyBullet's time unit: s (CGS)
            solver_iterations=self.solver_iterations,
            engine_substeps=self.engine_substeps,
            friction=self.friction,
            gravity=self.gravity,
            foot_max_force=self.foot_max_force,
            fixed_base=fixed_base,
            base_height=base_height,
        )

    def build_body(self, fixed_base: bool = False, base_height: float | None = None):
        """A :class:`sns_compiler.body.world.MusculoskeletalBody` for this mapping.

        Starts a PyBullet world, or a MuJoCo one with ``engine: mujoco`` (see
        ``world_settings``), with the URDF, its muscles and passive elements.

        Args:
            fixed_base: hold the thorax fixed in the air (a rig for single legs).
            base_height: height [cm] of the base link frame (default: feet on the ground).

        Raises:
            SNSError: the world's actuated joints differ from the mapping's.
        """
        from .world import BodyWorld, MusculoskeletalBody

        feet = {f.name: f.link for f in self.feet} or None
        engine: Any = BodyWorld
        body: Any = MusculoskeletalBody
        if self.engine == "mujoco":
            from .mujoco_world import MujocoBody, MujocoWorld

            engine, body = MujocoWorld, MujocoBody
        world = engine(self.model, self.world_settings(fixed_base, base_height), feet=feet)
        if world.joints != self.joints:
            raise SNSError.at(
                Loc(self.file), "actuated joints differ from the body's", "every revolute joint of the URDF"
            )
        return body(world, self.muscle_set(), self.passive_set())


# ---- loading ---------------------------------------------------------------------------------
@dataclass
class _Load:
    """What the section resolvers share while one mapping file is loaded: the validated models
    and positions of the mapping and of its imported file, the body, and one error collector.
    Each resolver records every problem of its section in ``err`` and returns what it could
    resolve (None for a value that failed); :func:`load_mapping` raises once, at the end."""

    file: str
    mf: MappingFile
    marks: Marks
    data: dict
    err: ErrorCollector
    model: URDFModel
    actuated: list[str]
    gen: GeneratedParams | None = None
    gmarks: Marks | None = None
    neuron_locs: dict[str, Loc] = field(default_factory=dict)

    def quantity(self, text: Any, dim: str, loc: Loc, what: str) -> float | None:
        """``text`` in canonical units (mV, nA, µS, nF, ms, rad, m, N, ...); None, with the
        error recorded at ``loc``, if it is not a ``dim`` quantity."""
        try:
            return parse_quantity(text, dim).value
        except UnitError as exc:
            noun = dim.replace("_", " ")
            self.err.add(loc, f"'{what}': {exc.message}", f"{_article(noun)} {noun} quantity")
            return None

    def body_quantity(self, text: Any, dim: str, loc: Loc, what: str) -> float | None:
        """As :meth:`quantity`, converted to body units (cm, g, s, dyn) unless neural."""
        v = self.quantity(text, dim, loc, what)
        return None if v is None else _to_body(v, dim)

    @property
    def gen_joints(self) -> dict[str, GenJoint]:
        return self.gen.joints if self.gen is not None else {}


def _article(noun: str) -> str:
    return "an" if noun[:1] in "aeiou" else "a"


def _to_body(value: float, dim: str) -> float:
    if dim in NEURAL:
        return value
    return canonical_to_body(value, dim)


@dataclass
class _Time:
    """The resolved ``time`` section."""

    physics_ms: float
    neural_ms: float
    substeps: int


def load_mapping(path: str | Path) -> Mapping:
    """Load, validate and resolve a mapping file and its imported parameter file.

    Every problem of every section is reported at once (one :class:`SNSError`); only a missing
    URDF or imported file, or a file that is not a valid mapping, stops the load at once.

    Args:
        path: the mapping YAML; the URDF and the imported file are relative to its directory.

    Returns:
        The resolved mapping, in body units (cm, g, s, dyn) with voltages in mV, currents in nA
        and time steps in ms.

    Raises:
        SNSError: every problem found, each at its file:line:col.
    """
    path = Path(path)
    data, marks = load_yaml(path)
    if not isinstance(data, dict):
        raise SNSError.at(
            marks.loc(()),
            "a mapping file must be a YAML mapping",
            "keys body, import, time, joints, sensors, feet",
        )
    mf = validate(MappingFile, data, marks)
    urdf_path = path.parent / mf.body
    if not urdf_path.is_file():
        raise SNSError.at(
            marks.loc(("body",)),
            f"URDF '{mf.body}' not found (looked in {urdf_path})",
            "a path relative to the mapping file",
        )
    model = load_urdf(urdf_path)
    actuated = [n for n in model.movable_joints if model.joints[n].type == "revolute"]
    cx = _Load(str(path), mf, marks, data, ErrorCollector(), model, actuated)
    _resolve_import(cx, path.parent)

    time = _resolve_time(cx)
    stop = _resolve_stop(cx)
    world = _resolve_world(cx)
    motor_rest = cx.quantity(mf.motor_rest, "voltage", marks.loc(("motor_rest",)), "motor_rest")
    _check_joint_names(cx)
    muscles = _resolve_muscles(cx)
    passive = _resolve_passive(cx)
    feet = _resolve_feet(cx)
    sensors = _resolve_sensors(cx)
    mujoco = _resolve_mujoco(cx)
    cx.err.raise_if_any()

    return Mapping(
        file=cx.file,
        urdf=urdf_path,
        model=model,
        dt_physics_ms=time.physics_ms,
        dt_neural=time.neural_ms,
        substeps=time.substeps,
        friction=mf.world.friction,
        solver_iterations=mf.time.solver_iterations,
        engine_substeps=mf.time.engine_substeps,
        max_tilt=stop[0],
        height_band=stop[1],
        foot_max_force=world[0],
        gravity=world[1],
        motor_rest=motor_rest,
        joints=actuated,
        muscles=muscles,
        passive=passive,
        sensors=sensors,
        feet=feet,
        neuron_locs=cx.neuron_locs,
        engine=mf.time.engine,
        mujoco=mujoco,
    )


def _resolve_import(cx: _Load, base: Path) -> None:
    """The imported parameter file (``import``), validated; a missing file stops the load."""
    mf = cx.mf
    if mf.import_ is None:
        return
    gpath = base / mf.import_
    if not gpath.is_file():
        raise SNSError.at(
            cx.marks.loc(("import",)),
            f"imported file '{mf.import_}' not found",
            "a parameter file relative to the mapping file",
        )
    gdata, cx.gmarks = load_yaml(gpath)
    cx.gen = validate(GeneratedParams, gdata, cx.gmarks)


def _resolve_time(cx: _Load) -> _Time | None:
    """``time``: the physics and neural steps (ms) and the neural steps per physics step."""
    tm, marks = cx.mf.time, cx.marks
    lp, ln = marks.loc(("time", "physics")), marks.loc(("time", "neural"))
    dtp = cx.quantity(tm.physics, "time", lp, "time.physics")
    dtn = cx.quantity(tm.neural, "time", ln, "time.neural")
    ok = dtp is not None and dtn is not None
    if dtp is not None and not (0 < dtp <= MAX_PHYSICS_STEP_MS):
        cx.err.add(lp, f"physics step {tm.physics} is out of range",
                   f"0 < physics <= {MAX_PHYSICS_STEP_MS:g} ms")
        ok = False
    if dtn is not None and not dtn > 0:
        cx.err.add(ln, f"neural step {tm.neural} is not positive", "neural > 0")
        ok = False
    if not ok:
        return None
    ratio = dtp / dtn
    k = int(round(ratio)) if ratio < 1e12 else 0
    if k < 1 or abs(ratio - k) > 1e-9 * max(1.0, ratio):
        cx.err.add(
            ln,
            f"neural step {tm.neural} does not divide the physics step {tm.physics} (ratio {ratio:g})",
            "physics = k·neural with k an integer >= 1",
        )
        return None
    if k > MAX_SUBSTEPS:
        cx.err.add(ln, f"neural step {tm.neural} gives {k} neural steps per physics step",
                   f"at most {MAX_SUBSTEPS}")
        return None
    return _Time(dtp, dtn, k)


def _resolve_stop(cx: _Load) -> tuple[float | None, tuple[float, float] | None]:
    """``stop``: the largest tilt (rad) and the thorax height band (cm) of a run."""
    stop, marks = cx.mf.stop, cx.marks
    max_tilt = cx.quantity(stop.max_tilt, "angle", marks.loc(("stop", "max_tilt")), "stop.max_tilt")
    h = [cx.quantity(v, "length", marks.loc(("stop", "height", i)), "stop.height")
         for i, v in enumerate(stop.height)]
    if max_tilt is not None and not (0 < max_tilt <= math.pi):
        cx.err.add(marks.loc(("stop", "max_tilt")), f"max_tilt {stop.max_tilt} is out of range",
                   "0 < max_tilt <= 180 deg")
    band = None
    if None not in h:
        if not (h[0] < h[1]):
            cx.err.add(marks.loc(("stop", "height")), f"height band {stop.height} is empty",
                       "[lower, upper] with lower < upper")
        band = (_to_body(h[0], "length"), _to_body(h[1], "length"))
    return max_tilt, band


def _resolve_mujoco(cx: _Load) -> dict[str, Any]:
    """``mujoco``: MujocoSettings fields (timeconst in s); an error with another engine."""
    m, marks = cx.mf.mujoco, cx.marks
    if m is None:
        return {}
    if cx.mf.time.engine != "mujoco":
        cx.err.add(marks.loc(("mujoco",), key=True), "a 'mujoco' section with time.engine "
                   f"'{cx.mf.time.engine}'", "time.engine: mujoco, or no 'mujoco' section")
        return {}
    tc = cx.quantity(m.timeconst, "time", marks.loc(("mujoco", "timeconst")), "mujoco.timeconst")
    if tc is not None and not tc > 0:
        cx.err.add(marks.loc(("mujoco", "timeconst")), f"timeconst {m.timeconst} is not positive",
                   "a time > 0")
    out: dict[str, Any] = {"joint_damping": m.joint_damping, "eq_solimp": m.foot_solimp,
                           "contact_solimp": m.contact_solimp}
    if tc is not None:
        out["timeconst"] = tc * 1e-3  # ms -> s, MuJoCo's (and PyBullet's) time unit here
    return out


def _resolve_world(cx: _Load) -> tuple[float | None, float | None]:
    """``world``: the sticky-foot force cap (dyn) and gravity (cm/s²)."""
    w, marks = cx.mf.world, cx.marks
    cap_loc = marks.loc(("world", "foot_max_force"))
    cap = cx.body_quantity(w.foot_max_force, "force", cap_loc, "world.foot_max_force")
    if cap is not None and not cap > 0:
        cx.err.add(cap_loc, f"foot_max_force {w.foot_max_force} is not positive",
                   "a force > 0 (the stick constraint's cap per axis)")
    gravity = cx.body_quantity(w.gravity, "acceleration", marks.loc(("world", "gravity")), "world.gravity")
    return cap, gravity


def _check_joint_names(cx: _Load) -> None:
    """Joint names of the mapping and the imported file are actuated joints of the body, and the
    imported file has an entry for every actuated joint."""
    mf, marks, actuated = cx.mf, cx.marks, cx.actuated
    for name in mf.joints:
        if name not in cx.model.joints or name not in actuated:
            cx.err.add(
                marks.loc(("joints", name), key=True),
                f"unknown actuated joint '{name}'{did_you_mean(name, actuated)}",
                f"a revolute joint of {mf.body}",
            )
    for name in cx.gen_joints:
        if name not in actuated:
            cx.err.add(
                cx.gmarks.loc(("joints", name), key=True),
                f"unknown actuated joint '{name}'{did_you_mean(name, actuated)}",
                f"a revolute joint of {mf.body}",
            )
    missing = [j for j in actuated if j not in cx.gen_joints]
    if missing:
        where = marks.loc(("import",)) if mf.import_ else marks.loc((), key=False)
        cx.err.add(
            where,
            f"no attachment points and passive parameters for {len(missing)} "
            f"joint(s): {', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''}",
            "an entry per actuated joint in the imported parameter file",
        )


def _resolve_muscles(cx: _Load) -> list[ResolvedMuscle]:
    """``muscle_defaults``, ``joints`` and the imported file's muscles: each Hill parameter from
    the muscle's own entry, else the defaults; attachment points from the imported file."""
    mf, marks, gmarks, err = cx.mf, cx.marks, cx.gmarks, cx.err
    default_vals: dict[str, float] = {}
    bad_default: set[str] = set()  # reported once at the default, not again per muscle
    for f in HILL:
        dv = getattr(mf.muscle_defaults, f)
        if dv is not None:
            v = cx.body_quantity(dv, HILL_DIM[f], marks.loc(("muscle_defaults", f)), f)
            if v is None:
                bad_default.add(f)
                continue
            default_vals[f] = v
            bad = _hill_range(f, v)
            if bad is not None:  # once here, not for every muscle that takes it
                err.add(marks.loc(("muscle_defaults", f)), f"'{f}' in muscle_defaults is {v:g} (body units)"
                        + bad[0], bad[1])
    muscles: list[ResolvedMuscle] = []
    nowhere: dict[str, list[str]] = {}
    for j in cx.actuated:
        gj = cx.gen_joints.get(j)
        if gj is None:  # reported by _check_joint_names
            continue
        mj = mf.joints.get(j, MapJoint())
        for role in ("flexor", "extensor"):
            gm: GenMuscle = getattr(gj, role)
            mm: MapMuscle = getattr(mj, role)
            here = ("joints", j, role)
            params: dict[str, float] = {}
            for f in HILL:
                gv, mv = getattr(gm, f), getattr(mm, f)
                if gv is not None and mv is not None:
                    err.add(
                        marks.loc(here + (f,), key=True),
                        f"'{f}' of {j}.{role} is a computed parameter (given in "
                        f"{gmarks.loc(here + (f,))}); it must not be set by hand",
                        "the value only in the generated file",
                    )
                    continue
                if gv is not None:
                    v = cx.body_quantity(gv, HILL_DIM[f], gmarks.loc(here + (f,)), f)
                elif mv is not None:
                    v = cx.body_quantity(mv, HILL_DIM[f], marks.loc(here + (f,)), f)
                elif f in default_vals:
                    params[f] = default_vals[f]  # checked once, above
                    continue
                elif f in bad_default or f == "rest_length":
                    continue
                else:
                    nowhere.setdefault(f, []).append(f"{j}.{role}")
                    continue
                if v is None:
                    continue
                params[f] = v
                bad = _hill_range(f, v)
                if bad is not None:
                    err.add(_param_loc(f, j, role, gm, mm, gmarks, marks),
                            f"'{f}' of {j}.{role} is {v:g} (body units)" + bad[0], bad[1])
            pts = [
                np.array([
                    _nan_if_none(cx.body_quantity(t, "length", gmarks.loc(here + (key, i)), key))
                    for i, t in enumerate(getattr(gm, key))
                ])
                for key in ("parent_point", "child_point")
            ]
            if np.all(np.isfinite(pts[0])) and np.all(np.isfinite(pts[1])):
                J = cx.model.joints[j]
                pr, cr0, _ = geometry_from_points(J.xyz, J.rot, J.axis, pts[0], pts[1])
                if float(np.linalg.norm(cr0 - pr)) < 1e-9:
                    err.add(gmarks.loc(here + ("child_point",)),
                            f"{j}.{role}: the attachment points coincide (a muscle of length 0)",
                            "distinct parent and child attachment points")
            if mm.motor_neuron is not None:
                cx.neuron_locs.setdefault(mm.motor_neuron, marks.loc(here + ("motor_neuron",)))
            loc = marks.loc(here) if j in mf.joints else gmarks.loc(here)
            muscles.append(
                ResolvedMuscle(f"{j}.{role}", j, role, pts[0], pts[1], params, mm.motor_neuron, loc)
            )
    for f, names in nowhere.items():
        err.add(
            marks.loc(("muscle_defaults",)) if "muscle_defaults" in cx.data else marks.loc(()),
            f"Hill parameter '{f}' is given nowhere for {len(names)} muscle(s) "
            f"({', '.join(names[:3])}{' ...' if len(names) > 3 else ''})",
            f"'{f}' in muscle_defaults, the muscle's entry or the generated file",
        )
    return muscles


def _hill_range(f: str, v: float) -> tuple[str, str] | None:
    """(message suffix, expected) if a Hill parameter's value is out of its range, else None."""
    if f in ("k_se", "k_pe", "b", "l_width", "rest_length") and not v > 0:
        return "", "> 0"
    if f in ("T_max", "S_m") and not v >= 0:
        return ": negative", ">= 0 (a muscle pulls; its tension rises with the motor-neuron voltage)"
    return None


def _nan_if_none(v: float | None) -> float:
    return math.nan if v is None else v


def _resolve_passive(cx: _Load) -> dict[str, dict[str, float]]:
    """The imported file's passive elements: per joint k_pass, c_pass (body units), x_rest (cm)."""
    passive: dict[str, dict[str, float]] = {}
    for j in cx.actuated:
        gj = cx.gen_joints.get(j)
        if gj is None:
            continue
        pv = {}
        for f, dim in (("k_pass", "stiffness"), ("c_pass", "damping"), ("x_rest", "length")):
            loc = cx.gmarks.loc(("joints", j, "passive", f))
            v = cx.body_quantity(getattr(gj.passive, f), dim, loc, f)
            if v is None:
                continue
            if f != "x_rest" and not v >= 0:
                cx.err.add(loc, f"'{f}' of {j} is negative", ">= 0")
            if f == "x_rest" and not v > 0:
                cx.err.add(loc, f"'x_rest' of {j} is {v:g} cm", "a rest length > 0")
            pv[f] = v
        passive[j] = pv
    return passive


def _resolve_feet(cx: _Load) -> list[ResolvedFoot]:
    """``feet``: each foot's link (a distal link, one foot per link) and its stick rule (mV)."""
    mf, marks, model, err = cx.mf, cx.marks, cx.model, cx.err
    feet: list[ResolvedFoot] = []
    foot_of_link: dict[str, str] = {}
    for name, fr in mf.feet.items():
        here = ("feet", name)
        if fr.link not in model.links:
            err.add(marks.loc(here + ("link",)),
                    f"unknown link '{fr.link}'{did_you_mean(fr.link, model.links)}", f"a link of {mf.body}")
            continue
        if fr.link == model.root:
            err.add(
                marks.loc(here + ("link",)),
                f"foot '{name}' names the base link '{fr.link}'",
                "a leg's distal link (a foot is a link below the base, e.g. '<leg>_tarsus')",
            )
            continue
        if fr.link in foot_of_link:
            err.add(
                marks.loc(here + ("link",)),
                f"feet '{foot_of_link[fr.link]}' and '{name}' name the same link '{fr.link}'",
                "one foot per link",
            )
            continue
        foot_of_link[fr.link] = name
        sa = rb = None
        if fr.neuron is not None:
            if fr.stick_above is None or fr.release_below is None:
                err.add(marks.loc(here), f"foot '{name}' has a neuron but not both 'stick_above' and "
                        "'release_below'", "both thresholds")
                continue
            sa = cx.quantity(fr.stick_above, "voltage", marks.loc(here + ("stick_above",)), "stick_above")
            rb = cx.quantity(fr.release_below, "voltage", marks.loc(here + ("release_below",)),
                             "release_below")
            if sa is None or rb is None:
                continue
            if rb > sa:
                err.add(
                    marks.loc(here + ("release_below",)),
                    f"release_below {fr.release_below} is above stick_above {fr.stick_above}",
                    "release_below <= stick_above",
                )
            cx.neuron_locs.setdefault(fr.neuron, marks.loc(here + ("neuron",)))
        feet.append(ResolvedFoot(name, fr.link, fr.neuron, sa, rb, fr.contact, marks.loc(here)))
    return feet


def _resolve_sensors(cx: _Load) -> list[ResolvedSensor]:
    """``sensors``: joint-angle, foot-load and contact currents (nA; A per rad or per dyn)."""
    sensors: list[ResolvedSensor] = []
    for i, s in enumerate(cx.mf.sensors):
        cx.neuron_locs.setdefault(s.neuron, cx.marks.loc(("sensors", i, "neuron")))
        n_err = len(cx.err.diagnostics)
        r = _resolve_sensor(cx, i, s)
        if len(cx.err.diagnostics) == n_err:  # a sensor with any error is not built
            sensors.append(r)
    return sensors


def _resolve_sensor(cx: _Load, i: int, s: Sensor) -> ResolvedSensor | None:
    """One sensor; every problem recorded (None where a value is missing)."""
    marks, err = cx.marks, cx.err
    here = ("sensors", i)
    loc = marks.loc(here)

    def q(key: str, dim: str, index: int | None = None) -> float | None:
        text = getattr(s, key) if index is None else getattr(s, key)[index]
        path = here + ((key,) if index is None else (key, index))
        return cx.quantity(text, dim, marks.loc(path), key)

    def offset() -> float | None:
        return 0.0 if s.offset is None else q("offset", "current")

    if s.joint_angle is not None:
        if s.joint_angle not in cx.actuated:
            err.add(
                marks.loc(here + ("joint_angle",)),
                f"unknown joint '{s.joint_angle}'{did_you_mean(s.joint_angle, cx.actuated)}",
                f"an actuated joint of {cx.mf.body}",
            )
        if s.gain is not None:
            A = q("gain", "current")
            return ResolvedSensor("joint_angle", s.neuron, s.joint_angle, A, offset(), loc=loc)
        lo, hi = q("range", "angle", 0), q("range", "angle", 1)
        R = q("current", "current")
        if lo is None or hi is None or R is None:
            return None
        if not hi > lo:
            err.add(marks.loc(here + ("range",)), f"empty angle range {s.range}", "[low, high], low < high")
            return None
        A = R / (hi - lo)
        return ResolvedSensor("joint_angle", s.neuron, s.joint_angle, A, -A * lo, lo, hi, loc=loc)
    foot = s.load if s.load is not None else s.contact
    key = "load" if s.load is not None else "contact"
    declared = list(cx.mf.feet)  # a foot with an error of its own is not reported again here
    if foot not in declared:
        err.add(marks.loc(here + (key,)), f"unknown foot '{foot}'{did_you_mean(foot, declared)}",
                "a foot named under 'feet'")
    if key == "load":
        A = _load_gain(cx, s.gain, marks.loc(here + ("gain",)))
        return ResolvedSensor("load", s.neuron, foot, A, offset(), loc=loc)
    return ResolvedSensor("contact", s.neuron, foot, current=q("current", "current"), loc=loc)


def _load_gain(cx: _Load, text: str, loc: Loc) -> float | None:
    """A load sensor's gain: a current per force, in nA per dyn."""
    try:
        q = parse_quantity(text)
    except UnitError as exc:
        cx.err.add(loc, f"'gain': {exc.message}", "a current per force, e.g. '1 nA/mN'")
        return None
    if q.dim != parse_quantity("1 nA/N").dim:
        cx.err.add(loc, f"'gain': '{text}' is not a current per force", "a current per force, e.g. '1 nA/mN'")
        return None
    return q.value / canonical_to_body(1.0, "force")


def _param_loc(f, j, role, gm, mm, gmarks, marks) -> Loc:
    if getattr(gm, f) is not None:
        return gmarks.loc(("joints", j, role, f))
    if getattr(mm, f) is not None:
        return marks.loc(("joints", j, role, f))
    return marks.loc(("muscle_defaults", f))
