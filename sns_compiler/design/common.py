"""Shared helpers of the design tools: atomic writes, YAML output, quantities."""

from __future__ import annotations

import contextlib
import math
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import AfterValidator, BaseModel, ConfigDict, Field

from .. import fileio
from ..errors import Loc, SNSError
from ..validation import validate
from ..yamlio import load_yaml

LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` atomically (:func:`sns_compiler.fileio.atomic_write_text`); the design tools
    create missing directories of their outputs (documented in ``sns design --help``)."""
    return fileio.atomic_write_text(path, text, make_parents=True)


def save_figure(fig: Any, path: str | Path, **kw: Any) -> Path:
    """A design figure, written atomically (the figures directory is created if missing)."""
    return fileio.save_figure(fig, path, make_parents=True, **kw)


def write_yaml(path: str | Path, data: Any, header: str = "") -> Path:
    """Write ``data`` as block-style YAML (keys in their order, UTF-8), atomically.

    Args:
        path: the file to write; missing parent directories are created.
        data: plain data (dicts, lists, strings, numbers) as :func:`yaml.safe_dump` takes it.
        header: text put before the data as ``#`` comment lines (one per line of ``header``).

    Returns:
        The path written.
    """
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=110)
    if header:
        text = "".join(f"# {ln}\n" if ln else "#\n" for ln in header.splitlines()) + text
    return atomic_write_text(path, text)


def read_yaml(path: str | Path, what: str, model: type[BaseModel] | None = None) -> Any:
    """A generated file read through the project's loader (positions, YAML 1.2 scalars, limits)
    and, with ``model``, validated against it: a mutated file is an SNSError at its line and
    column, never a KeyError deep in a stage. Returns plain data (the model's dump)."""
    p = Path(path)
    if not p.is_file():
        raise SNSError.at(Loc(str(p)), f"{what} not found", f"run the stage that writes {p.name} first")
    data, marks = load_yaml(p)
    if model is None:
        return data
    return validate(model, data, marks).model_dump(by_alias=True, exclude_none=True)


_NUM = r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"


def _finite_quantity(unit: str) -> Any:
    def check(text: str) -> str:
        number, _, got = text.partition(" ")
        if not re.fullmatch(_NUM, number) or got != unit:
            raise ValueError(f"found {text!r}, expected a number and the unit {unit!r}")
        if not math.isfinite(float(number)):
            raise ValueError(f"{text!r} is not finite")
        return text

    return Annotated[str, AfterValidator(check)]


FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]


class _Gen(BaseModel):
    model_config = ConfigDict(extra="allow")


class PostureJoint(_Gen):
    """One joint of posture.yaml: ``x`` its rest angle relative to its limits (eq. 6: 0 at the
    lower, 1 at the upper limit), ``theta`` the rest angle itself (``"0.52 rad"``)."""

    x: FiniteFloat
    theta: _finite_quantity("rad")


class PostureFile(_Gen):
    """posture.yaml (sns design posture)."""

    joints: dict[str, PostureJoint]


class PassiveJoint(_Gen):
    """One joint of passive.yaml: stiffness ``k_joint`` (``"… N*m/rad"``) and damping ``c_joint``
    (``"… N*m*s/rad"``); other keys of the file are kept but not checked."""

    k_joint: _finite_quantity("N*m/rad")
    c_joint: _finite_quantity("N*m*s/rad")


class PassiveFile(_Gen):
    """passive.yaml (sns design passive)."""

    joints: dict[str, PassiveJoint]


class Gains(_Gen):
    """The four tuned values of one joint: the P and I synapse conductances ``G_syn_P``,
    ``G_syn_I`` (``"… uS"``) and the maximum tensions ``T_max_ext``, ``T_max_flx`` of its extensor
    and flexor (``"… N"``)."""

    G_syn_P: _finite_quantity("uS")
    G_syn_I: _finite_quantity("uS")
    T_max_ext: _finite_quantity("N")
    T_max_flx: _finite_quantity("N")


class StepMetrics(_Gen):
    """Metrics of one reference step as tuning.yaml records them: ``rise`` and ``settling`` (s),
    ``overshoot`` (% of the step); defined in :mod:`sns_compiler.design.metrics`."""

    rise: FiniteFloat
    overshoot: FiniteFloat
    settling: FiniteFloat


class Summary(_Gen):
    """The worst step of a joint: largest rise and settling time (s) and overshoot (%)."""

    rise_max: FiniteFloat
    overshoot_max: FiniteFloat
    settling_max: FiniteFloat


class TunedJoint(Gains):
    """One joint of tuning.yaml: the tuned :class:`Gains`, the start values, the metrics of every
    step in the body rig and the worst ones in both rigs, eq. (8) before and after, and how
    the run went (evaluation budget, wall times in s). ``k_P``, ``k_I`` and ``g_int`` are the
    parameters of the library's PI template that give the tuned conductances."""

    start: Gains
    steps_body: list[StepMetrics] = Field(min_length=1)
    summary_1dof: Summary
    summary_body: Summary
    eq8_start: FiniteFloat
    eq8_tuned: FiniteFloat
    eq8_body: FiniteFloat
    eq8_start_body: FiniteFloat | None = None
    peak_tension_ext: _finite_quantity("N") | None = None
    peak_tension_flx: _finite_quantity("N") | None = None
    budget: int | None = None
    refine: int | None = None
    pi_params: dict[str, str] | None = None
    # the PI template's parameters the gains correspond to (what a network instantiates)
    k_P: FiniteFloat | None = None
    k_I: FiniteFloat | None = None
    g_int: _finite_quantity("uS") | None = None
    seconds_tune: FiniteFloat | None = None
    seconds_body: FiniteFloat | None = None


class TuningFile(_Gen):
    """tuning.yaml and tuning.partial.yaml (sns design tune)."""

    joints: dict[str, TunedJoint] = Field(default_factory=dict)
    pi_params: dict[str, str] | None = None
    wall_time_s: FiniteFloat | None = None
    rig_engine: Literal["pybullet", "mujoco"] | None = None  # the body rig's engine (time.engine)


class FootRule(_Gen):
    """A foot of the mapping's ``feet:`` table given as ``{link: <URDF link name>}``."""

    link: str


class MappingHead(_Gen):
    """What the design tools read of a body mapping before its params exist."""

    body: str
    feet: dict[str, FootRule | str] | None = None
    import_: str | None = Field(default=None, alias="import")


@contextlib.contextmanager
def locked(path: str | Path) -> Iterator[None]:
    """An exclusive lock (fcntl.flock) on ``<path>.lock`` beside ``path``, held for the block: two
    design runs that read, merge and write the same file take turns."""
    import fcntl

    lock = Path(path).with_name(Path(path).name + ".lock")
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


def q(value: float, unit: str) -> str:
    """A quantity string as the mapping files use them."""
    return f"{value:.6g} {unit}"


def leg_of(joint: str) -> str:
    """The leg a joint belongs to, from its name: ``"L1_CTr"`` → ``"L1"``."""
    return joint.split("_", 1)[0]
