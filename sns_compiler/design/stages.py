"""The design stages as functions: read the body and mapping, write generated files and figures.

Files (in the directory of the params file, ``bodies/simroach2/generated/`` by default):

* ``posture.yaml``  — rest angles per joint (posture stage);
* ``passive.yaml``  — weight torque, k_j, c_j, I_eff, ζ per joint (passive stage);
* ``params.yaml``   — the file the mapping imports (muscles stage; rewritten by the tune stage
  with the tuned T_max and the matching y_off);
* ``tuning.yaml``   — tuned G_syn,P, G_syn,I, T_max,ext, T_max,flx and metrics per joint
  (``tuning.partial.yaml`` while a run is under way).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .. import fileio
from ..body.mapping import load_mapping
from ..body.units import body_to_si
from ..body.urdf_model import URDFModel, load_urdf
from ..body.world import _sphere_radius
from ..errors import Loc, SNSError
from ..yamlio import load_yaml
from . import muscles as mus
from . import passive as pas
from . import posture as pos
from .common import (
    MappingHead,
    PassiveFile,
    PostureFile,
    TuningFile,
    atomic_write_text,
    q,
    read_yaml,
    save_figure,
    write_yaml,
)

H_DES = 1.2  # cm (paper §2.5.1)


@dataclass
class Body:
    """What the design stages need of a body: its mapping file, URDF and kinematic model, the
    tarsus link of each leg, the foot contact radius (cm), the revolute joints and the physics
    engine its rig runs on (the mapping's ``time.engine``)."""

    mapping_path: Path
    urdf: Path
    model: URDFModel
    feet: dict[str, str]  # leg -> tarsus link
    foot_radius: float
    joints: list[str]
    engine: str = "pybullet"  # the mapping's time.engine (the schema's default: pybullet)


def load_body(mapping_path: str | Path) -> Body:
    """The URDF and feet of a mapping, read without resolving its imported params (which the
    design tools are about to write).

    Feet come from the mapping's ``feet:`` table, or else are every link named ``*_tarsus``.
    Raises SNSError if the mapping is missing or is not a mapping file, or if its URDF is
    missing, not a regular file, too large or invalid.
    """
    p = Path(mapping_path)
    if not p.is_file():
        raise SNSError.at(Loc(str(p)), "mapping file not found", "--body PATH to a mapping YAML")
    raw, marks = load_yaml(p)
    if not isinstance(raw, dict) or "body" not in raw:
        raise SNSError.at(Loc(str(p)), "not a mapping file (no 'body' key)", "a mapping YAML with body: URDF")
    data = read_yaml(p, "mapping file", MappingHead)
    # the URDF must be a regular file under the size limit (not /dev/zero, a FIFO or a directory)
    where = marks.loc(("body",))
    urdf = fileio.resolve_input(
        p.parent,
        data["body"],
        where,
        [p.parent.resolve()],
        "URDF file",
        "a URDF file relative to the mapping",
    )
    fileio.read_input_bytes(urdf, where, f"URDF file '{data['body']}'")
    model = load_urdf(urdf)
    feet = {}
    for leg, rule in (data.get("feet") or {}).items():
        feet[leg] = rule["link"] if isinstance(rule, dict) else str(rule)
    if not feet:
        feet = {n[: -len("_tarsus")]: n for n in model.links if n.endswith("_tarsus")}
    radius = _sphere_radius(str(urdf), list(feet.values()))
    joints = [n for n in model.movable_joints if model.joints[n].type == "revolute"]
    time_sec = raw.get("time") if isinstance(raw.get("time"), dict) else {}
    engine = str(time_sec.get("engine", "pybullet"))  # checked when the mapping is loaded in full
    return Body(p, urdf, model, feet, radius, joints, engine)


def gen_dir(params_out: str | Path) -> Path:
    """The directory of the generated files: the one that holds the params file."""
    return Path(params_out).parent


# ---- 1. posture -------------------------------------------------------------------------------
def run_posture(body: Body, params_out: Path, fig_dir: Path, h_des: float = H_DES, log=print) -> dict:
    """Stage 1 (``sns design posture``): solve the rest posture of every leg (eqs. 6-7).

    Writes ``posture.yaml`` beside ``params_out`` and ``posture_sliders.png`` (Fig. 7c) into
    ``fig_dir``.

    Args:
        body: the body, from :func:`load_body`.
        params_out: the generated params file; only its directory is used here.
        fig_dir: the directory of the figure.
        h_des: the height of the body frame above the ground contact of each foot (cm).
        log: where progress lines go.

    Returns:
        The data written to posture.yaml.

    Raises:
        SNSError: a leg cannot reach ``h_des`` within its joint limits.
    """
    results = []
    for leg, foot in body.feet.items():
        results.append(pos.solve_leg(body.model, foot, h_des, body.foot_radius, leg=leg))
    bad = [r.leg for r in results if not r.success]
    if bad:
        raise SNSError.at(
            Loc(str(body.urdf)),
            f"no rest posture with g(x) = {h_des} cm for legs {bad}",
            "a body whose legs reach the desired height within their limits",
        )
    near = pos.nearest_limit(results)
    data: dict[str, Any] = {
        "generated_by": "sns design posture",
        "h_des": q(h_des, "cm"),
        "solver": "scipy.optimize.minimize SLSQP (eqs. 6-7, equality constraint g(x) = h_des)",
        "nearest_limit": {"joint": near[0], "distance_x": round(near[1], 6), "side": near[2]},
        "legs": {},
        "joints": {},
    }
    for r in results:
        data["legs"][r.leg] = {"f": round(r.f, 9), "g": q(r.g, "cm"), "iterations": r.nit}
        for n, x, t in zip(r.joints, r.x, r.theta, strict=True):
            data["joints"][n] = {"x": round(float(x), 9), "theta": q(float(t), "rad")}
    out = write_yaml(
        gen_dir(params_out) / "posture.yaml", data, "GENERATED by 'sns design posture' -- do not edit"
    )
    fileio.output_directory(fig_dir, "--figures")
    pos.plot_sliders(results, fig_dir / "posture_sliders.png")
    for r in results:
        log(f"  {r.leg}: f = {r.f:.6f}, g = {r.g:.9f} cm, x = {np.round(r.x, 3).tolist()}")
    log(f"joint nearest its limit: {near[0]} (x = {near[1]:.3f} from its {near[2]} limit)")
    log(f"wrote {out}, {fig_dir / 'posture_sliders.png'}")
    return data


def rest_angles(params_out: Path) -> dict[str, float]:
    """The rest angle of each joint (rad) from posture.yaml beside ``params_out``.

    Raises SNSError if posture.yaml is missing or invalid.
    """
    data = read_yaml(
        gen_dir(params_out) / "posture.yaml", "posture.yaml (run 'sns design posture')", PostureFile
    )
    return {n: float(str(v["theta"]).split()[0]) for n, v in data["joints"].items()}


# ---- 2. passive -------------------------------------------------------------------------------
def run_passive(body: Body, params_out: Path, fig_dir: Path, log=print) -> dict:
    """Stage 2 (``sns design passive``): stiffness and damping of every joint (§2.5.2).

    Reads posture.yaml, writes ``passive.yaml`` (weight torque, k_j, c_j, I_eff, ζ per joint, in
    SI strings) beside ``params_out`` and ``passive.png`` into ``fig_dir``; returns the data
    written. Raises SNSError if posture.yaml is missing or invalid.
    """
    q0 = rest_angles(params_out)
    res = pas.body_passive(body.model, body.feet, q0)
    data: dict[str, Any] = {
        "generated_by": "sns design passive",
        "rule": f"k = |J^T (0,0,W/{len(body.feet)})| / {pas.DEFLECTION} rad (floor {pas.FLOOR:.0%} of the "
        f"leg's largest); c = 2*zeta*sqrt(k*I_eff), zeta = {pas.ZETA}",
        "joints": {},
    }
    for r in res:
        data["joints"][r.joint] = {
            "tau_weight": q(body_to_si(r.tau, "torque"), "N*m"),
            "k_joint": q(body_to_si(r.k, "torque"), "N*m/rad"),
            "c_joint": q(body_to_si(r.c, "torque"), "N*m*s/rad"),
            "I_eff": q(r.inertia * 1e-7, "kg*m^2"),
            "zeta": round(r.zeta, 6),
            "floored": bool(r.floored),
        }
    out = write_yaml(
        gen_dir(params_out) / "passive.yaml", data, "GENERATED by 'sns design passive' -- do not edit"
    )
    ks = [r.k * 1e-7 for r in res]
    cs = [r.c * 1e-7 for r in res]
    log(f"  k_j: {min(ks):.3e} .. {max(ks):.3e} N*m/rad ({sum(r.floored for r in res)} joints at the floor)")
    log(f"  c_j: {min(cs):.3e} .. {max(cs):.3e} N*m*s/rad; zeta = {pas.ZETA} for all")
    _plot_passive(res, fig_dir / "passive.png")
    log(f"wrote {out}, {fig_dir / 'passive.png'}")
    return data


def _plot_passive(res, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [r.joint for r in res]
    fig, axes = plt.subplots(3, 1, figsize=(10, 6.5), sharex=True)
    x = np.arange(len(names))
    axes[0].bar(x, [abs(r.tau) * 1e-7 * 1e6 for r in res], color="C0")
    axes[0].set_ylabel("|τ_weight| (µN·m)")
    axes[1].bar(x, [r.k * 1e-7 * 1e6 for r in res], color=["C1" if r.floored else "C2" for r in res])
    axes[1].set_ylabel("k_j (µN·m/rad)")
    axes[2].bar(x, [r.c * 1e-7 * 1e9 for r in res], color="C4")
    axes[2].set_ylabel("c_j (nN·m·s/rad)")
    axes[2].set_xticks(x)
    axes[2].set_xticklabels(names, rotation=90, fontsize=7)
    axes[0].set_title("Passive joints (§2.5.2): weight torque, stiffness (orange = floor), damping (ζ = 2)")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def passive_values(params_out: Path) -> dict[str, dict[str, float]]:
    """k_j (dyn·cm/rad), c_j (dyn·cm·s/rad) per joint from passive.yaml."""
    data = read_yaml(
        gen_dir(params_out) / "passive.yaml", "passive.yaml (run 'sns design passive')", PassiveFile
    )
    out = {}
    for n, v in data["joints"].items():
        out[n] = {
            "k": float(v["k_joint"].split()[0]) * 1e7,
            "c": float(v["c_joint"].split()[0]) * 1e7,
        }
    return out


# ---- 3. muscles -------------------------------------------------------------------------------
def muscle_table(body: Body, params_out: Path) -> dict[str, dict[str, Any]]:
    """Per joint: geometry, rest lengths, moment arm, k_pass, c_pass and the T_max start rule."""
    q0 = rest_angles(params_out)
    pv = passive_values(params_out)
    table = {}
    for n in body.joints:
        pts = mus.attachment_points(body.model, n)
        L = []
        s = []
        for pp, cp in pts:
            length, slope = mus.length_and_arm(body.model, n, pp, cp, q0.get(n, 0.0))
            L.append(length)
            s.append(slope)
        r_f = abs(s[0])
        r_e = abs(s[1])
        k, c = pv[n]["k"], pv[n]["c"]
        table[n] = {
            "points": pts,
            "rest_length": L,
            "arm": (r_f, r_e),
            "k_pass": k / r_f**2,  # dyn/cm
            "c_pass": c / r_f**2,  # dyn·s/cm
            "x_rest": L[0],
            "T_max": (k * 1.0 / r_f, k * 1.0 / r_e),  # dyn: T_max·r = k_j·1 rad (start value)
        }
    return table


def params_document(body: Body, table: dict, T_max: dict[str, tuple[float, float]] | None, by: str) -> dict:
    """The generated params file in the body's format (GeneratedParams of sns_compiler.body.mapping)."""
    joints: dict[str, Any] = {}
    for n in body.joints:
        t = table[n]
        tm = (T_max or {}).get(n, t["T_max"])
        entry: dict[str, Any] = {}
        for k, role in enumerate(("flexor", "extensor")):
            pp, cp = t["points"][k]
            T = tm[k]
            entry[role] = {
                "parent_point": [q(float(v), "cm") for v in pp],
                "child_point": [q(float(v), "cm") for v in cp],
                "rest_length": q(t["rest_length"][k], "cm"),
                "T_max": q(body_to_si(T, "force"), "N"),
                "l_width": q(mus.l_width_for(t["rest_length"][k]), "cm"),
                "S_m": q(mus.S_M, "/mV"),
                "x_off": q(mus.X_OFF, "mV"),
                "y_off": q(body_to_si(mus.y_off_for(T), "force"), "N"),
            }
        entry["passive"] = {
            "k_pass": q(body_to_si(t["k_pass"], "stiffness"), "N/m"),
            "c_pass": q(body_to_si(t["c_pass"], "damping"), "N*s/m"),
            "x_rest": q(t["x_rest"], "cm"),
        }
        joints[n] = entry
    return {"generated_by": by, "joints": joints}


HEADER = (
    "GENERATED by the design tools ('{by}') -- do not edit by hand.\n"
    "SimRoach2 paper §2.5: rest posture (posture.yaml), passive joints (passive.yaml), muscles,\n"
    "and T_max from the PI tuning (tuning.yaml) when present. See docs/design.md."
)


def run_muscles(body: Body, params_out: Path, fig_dir: Path, log=print) -> dict:
    """Stage 3 (``sns design muscles``): write the params file the body's mapping imports.

    Attachment points, rest lengths, l_width, S_m, x_off, y_off and the passive element of every
    muscle, with T_max from tuning.yaml when it exists and the start rule otherwise; the file is
    loaded back through the mapping before returning, and ``muscle_curves.png`` is drawn into
    ``fig_dir``. Returns the document written. Raises SNSError if an input file is missing or
    invalid, or the written file does not load.
    """
    table = muscle_table(body, params_out)
    tuned = tuned_T_max(params_out)
    by = "sns design muscles" + (" + tune" if tuned else "")
    doc = params_document(body, table, tuned, by)
    write_yaml(params_out, doc, HEADER.format(by=by))
    check_params_load(body, params_out)
    arms = [v["arm"][0] for v in table.values()]
    L = [x for v in table.values() for x in v["rest_length"]]
    log(f"  rest lengths {min(L):.4f} .. {max(L):.4f} cm, moment arms {min(arms):.4f} .. {max(arms):.4f} cm")
    log(
        f"  k_se {mus.K_SE} N/m, k_pe {mus.K_PE} N/m, b {mus.B} N*s/m (mapping muscle_defaults);"
        f" l_width = {mus.WIDTH} L_rest; S_m {mus.S_M} /mV, x_off {mus.X_OFF} mV; y_off: T_ce(-60 mV) = 0"
    )
    _plot_muscle_curves(fig_dir / "muscle_curves.png")
    log(f"wrote {params_out}{' (with tuned T_max)' if tuned else ''}, {fig_dir / 'muscle_curves.png'}")
    return doc


def tuned_T_max(params_out: Path) -> dict[str, tuple[float, float]] | None:
    """The tuned (flexor, extensor) T_max of each joint (dyn) from tuning.yaml beside
    ``params_out``; None if there is no tuning.yaml. Raises SNSError if it is invalid."""
    p = gen_dir(params_out) / "tuning.yaml"
    if not p.is_file():
        return None
    data = read_yaml(p, "tuning.yaml", TuningFile)
    out = {}
    for n, v in (data.get("joints") or {}).items():
        out[n] = (float(v["T_max_flx"].split()[0]) * 1e5, float(v["T_max_ext"].split()[0]) * 1e5)
    return out


def check_params_load(body: Body, params_out: Path):
    """Load the body's mapping with ``params_out`` as its import (a temporary copy of the mapping
    next to nothing else), so a bad generated file fails here and not in the lead's run."""
    import tempfile

    data, _ = load_yaml(body.mapping_path)
    if not isinstance(data, dict):
        raise SNSError.at(Loc(str(body.mapping_path), 1, 1), "not a mapping file", "a mapping YAML")
    data["body"] = str(body.urdf)
    data["import"] = str(Path(params_out).resolve())
    with tempfile.TemporaryDirectory() as tmp:
        mp_path = Path(tmp) / "mapping.yaml"
        atomic_write_text(mp_path, yaml.safe_dump(data, sort_keys=False))
        return load_mapping(mp_path)


def _plot_muscle_curves(path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.4))
    V = np.linspace(-70, -30, 200)
    T = [mus.t_ce(v, 1.0, mus.S_M, mus.X_OFF, mus.y_off_for(1.0)) for v in V]
    a.plot(V, T)
    a.axvline(-60, color="0.5", ls=":")
    a.set_xlabel("motor neuron V (mV)")
    a.set_ylabel("T_ce / T_max")
    a.set_title("stimulus-tension (eq. 3), 0 at -60 mV", fontsize=9)
    rel = np.linspace(0.5, 1.5, 200)
    b.plot(rel * 100, [mus.active_length_factor(r, 1.0, mus.WIDTH) for r in rel])
    for v in (67, 133):
        b.axvline(v, color="0.5", ls=":")
    b.set_xlabel("length (% of rest)")
    b.set_ylabel("active fraction")
    b.set_title("length-tension (eq. 2), zero at 67 % / 133 %", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def mapping_with_params(body: Body, params_out: Path):
    """The body's mapping loaded with ``params_out`` as its import (see :func:`check_params_load`)."""
    return check_params_load(body, params_out)


__all__ = ["load_body", "run_posture", "run_passive", "run_muscles", "math"]
