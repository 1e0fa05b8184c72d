"""Write ``generated/gains.yaml``: the tuned joint controllers' parameters and the legs' stroke
kinematics as network params.

Run from the repository root after ``sns design tune``:
``.venv/bin/python networks/simroach2/make_gains.py``. The walking network imports the file with
``params: true`` (docs/language.md, "Imports"), so the gains ``sns design`` tuned and the
controller capacitance it tuned them with reach the network from one place
(``bodies/simroach2/generated/tuning.yaml``); the joint ranges come from the body's URDF.
``tests/test_walking_network.py`` checks that the committed file is what this script writes.

Stroke kinematics (the paper's joint-specific gains, computed offline from the leg's inverse
kinematics; Szczecinski et al. 2017): per leg, the joint angles that put the tarsus at its AEP and
its PEP, a stride STRIDE cm ahead of and behind a centre shifted by CENTRE (front legs reach less
far forward, hind legs less far back within the body's joint limits), with the thorax DROP cm
below its rest height (the height the body walks at, not the one it stands at), solved by
bounded least squares over the leg's five joints with a small pull towards the rest posture
(:func:`sns_compiler.body.scripted_gait.stroke_angles`).

Height control (paper §2.4.4; docs/walking.md): per leg, the partial derivatives of the tarsus
height below the thorax frame (body frame, −z of the tarsus) with respect to ThC2, CTr and FTi
at the stroke's centre posture solved HEIGHT_DROP cm below the rest height (the desired
posture), by the URDF's forward kinematics; they become the gains of the leg's
``height_control`` unit (``networks/lib/height.yaml``): addition gains k_j = |w_j|·range_j/S,
S = Σ|w_j|·range_j (Σk = 1), over the joints whose |w_j|·range_j is at least 2 % of the
leg's sum, the reference level of its 'length' neuron at the desired posture
(the steady state of the relay, addition chain there, rule ``steady_state``), and the output
conductance per unit of loop gain (``hc_g``: the CTr command moves by height_gain/|w_CTr| rad
per cm of height error, from the chain's small-signal gain at the reference and the steady
state of CTr's commanded-position neuron linearised there). ThC1, ThC3 and TrF
are left out (their weights are under 0.03 cm/rad at that posture), and so is the front legs'
FTi (0.006 cm/rad: the front tibia is nearly vertical there).

``--stride CM`` and ``--drop CM`` write a variant (to ``--out``) for experiments; the committed
file is written with the defaults below.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

from sns_compiler.body.mapping import load_mapping  # noqa: E402
from sns_compiler.body.scripted_gait import stroke_angles  # noqa: E402
from sns_compiler.design.common import TuningFile, read_yaml  # noqa: E402

MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
TUNING = ROOT / "bodies" / "simroach2" / "generated" / "tuning.yaml"
OUT = HERE / "generated" / "gains.yaml"
STRIDE = 1.0  # cm, foot travel relative to the body in stance
CENTRE = {"1": -0.15, "2": 0.0, "3": 0.15}  # cm, stride centre ahead of the rest foot position
DROP = 0.25  # cm: the thorax walks at about 0.95 cm, 0.25 cm below its 1.2 cm rest height (sns walk)
HEIGHT_DROP = 0.25  # cm: the desired height of height control, below the rest height
HEIGHT_JOINTS = ("ThC2", "CTr", "FTi")  # the joints of the leg-length estimate
R_MV = 20.0  # mV, the networks' operating range
COPY_DE = 160.0  # mV, the leg's 'copy' synapse (pp -> relay)
ADD_DE = 220.0  # mV, the height_control template's addition and subtraction
K_ERR = 5.0  # the height_control subtraction's gain
DE_INH = -40.0  # mV, the height unit's synapse onto CTr's commanded position
MIN_SHARE = 0.02  # a joint whose |dh/dθ|·range is under this share of the leg's sum is left out


def _copy(U: float) -> float:
    """A relay's level (mV) behind the leg's 'copy' synapse (transmission k = 1, dE = 160 mV)
    from a neuron at U (mV)."""
    from sns_compiler.rules import steady_state, transmission

    g = transmission(k=1, R=R_MV, dE=COPY_DE)
    return steady_state(I_app=0.0, G_m=1.0, g=g, a=min(max(U / R_MV, 0.0), 1.0), dE=COPY_DE)


def height_weights(mp, leg: str, drop: float = HEIGHT_DROP) -> tuple[dict[str, float], dict[str, float]]:
    """(desired posture: joint -> rad, w: joint -> dh/dθ in cm/rad) of ``leg``'s height h, the
    tarsus below the thorax frame (−z in the body frame), at the stroke centre ``drop`` cm
    below the rest height, for the joints of HEIGHT_JOINTS."""
    m = mp.model
    post = {j: a for j, (a, _) in stroke_angles(mp, leg, 0.0, CENTRE[leg[1]], drop).items()}
    names, J = m.jacobian(f"{leg}_tarsus", q=post)
    w = {n: -float(J[2, i]) for i, n in enumerate(names) if n.split("_", 1)[1] in HEIGHT_JOINTS}
    return post, w


def length_level(mp, leg: str, q: dict[str, float], k: dict[str, float]) -> float:
    """Steady state (mV) of the height_control unit's 'length' neuron of ``leg`` at joint
    angles ``q`` (rad): perceived positions R·(θ − θmin)/(θmax − θmin), their relays behind the
    'copy' synapses, the addition of gains ``k``."""
    from sns_compiler.rules import addition, steady_state

    gs, acts = [], []
    for j, kj in k.items():
        J = mp.model.joints[j]
        U = R_MV * (q[j] - J.lower) / (J.upper - J.lower)
        gs.append(addition(k=kj, R=R_MV, dE=ADD_DE))
        acts.append(min(max(_copy(U) / R_MV, 0.0), 1.0))
    return steady_state(I_app=0.0, G_m=1.0, g=gs, a=acts, dE=[ADD_DE] * len(gs))


def err_level(U_len: float, U_ref: float) -> float:
    """Steady state (mV) of the unit's 'err' neuron (subtraction of gain K_ERR)."""
    from sns_compiler.rules import steady_state, subtraction, transmission

    ge = transmission(k=K_ERR, R=R_MV, dE=ADD_DE)
    gi = subtraction(g_exc=ge, dE_exc=ADD_DE, dE=-40.0)
    a = lambda U: min(max(U / R_MV, 0.0), 1.0)  # noqa: E731
    return steady_state(I_app=0.0, G_m=1.0, g=[ge, gi], a=[a(U_len), a(U_ref)], dE=[ADD_DE, -40.0])


def out_level(U_err: float) -> float:
    """Steady state (mV) of the unit's 'out' neuron with the gate open (transmission k = 1 from
    'err', the interneuron silent)."""
    from sns_compiler.rules import steady_state, transmission

    g = transmission(k=1, R=R_MV, dE=ADD_DE)
    return steady_state(I_app=0.0, G_m=1.0, g=g, a=min(max(U_err / R_MV, 0.0), 1.0), dE=ADD_DE)


def height_gains(mp, leg: str, drop: float = HEIGHT_DROP) -> dict[str, float]:
    """The height_control parameters of ``leg``: k_ThC2, k_CTr, k_FTi (addition gains), ref
    (mV), kout (output gain per unit loop gain), and the weights w_* (cm/rad) and S (cm)."""
    post, w_all = height_weights(mp, leg, drop)
    rng = {j: mp.model.joints[j].upper - mp.model.joints[j].lower for j in w_all}
    total = sum(abs(w_all[j]) * rng[j] for j in w_all)
    w = {j: v for j, v in w_all.items() if abs(v) * rng[j] >= MIN_SHARE * total}
    if any(v >= 0 for v in w.values()):
        raise ValueError(f"{leg}: a leg-length weight is not negative: {w}")
    S = sum(-w[j] * rng[j] for j in w)
    k = {j: -w[j] * rng[j] / S for j in w}
    ref = length_level(mp, leg, post, k)
    # small-signal gain of err per cm of height lost: CTr levated by 0.01 rad shortens the leg
    ctr = f"{leg}_CTr"
    dq = 0.01
    q1 = dict(post, **{ctr: post[ctr] + dq})
    de = out_level(err_level(length_level(mp, leg, q1, k), ref))
    s = de / (-w[ctr] * dq)  # mV of 'out' per cm of height lost
    # the CTr command: cp sits at U0 (its level at the desired angle); an inhibitory synapse of
    # conductance g from 'out' moves it by g·(U_out/R)·(dE − U0)/G_m for small U_out (the steady
    # state linearised at a = 0), so g = (dU_cp/dU_out)·R·G_m/(U0 − dE) with dU_cp/dU_out the
    # gain that moves CTr's command by 1/|w_CTr| rad per cm
    U0 = R_MV * (post[ctr] - mp.model.joints[ctr].lower) / rng[ctr]
    kout = (R_MV / rng[ctr]) / (-w[ctr] * s)
    g_out = kout * R_MV * 1.0 / (U0 - DE_INH)
    out = {f"k_{j.split('_', 1)[1]}": k[j] for j in w}
    out.update(ref=ref, g_out=g_out, S=S, s=s, **{f"w_{j.split('_', 1)[1]}": w_all[j] for j in w_all})
    return out


def gains_yaml(stride: float = STRIDE, drop: float = DROP) -> str:
    """The text of ``generated/gains.yaml``, with the legs' strokes of ``stride`` cm solved with
    the thorax ``drop`` cm below its rest height.

    Raises:
        ValueError: a stroke end out of a leg's reach.
    """
    mp = load_mapping(MAPPING)
    data = read_yaml(TUNING, "tuning.yaml", TuningFile)
    joints = data["joints"]
    pi = {str(k): str(v) for k, v in (data.get("pi_params") or {}).items()}
    lines = [
        "# yaml-language-server: $schema=../../../sns.schema.json",
        "# GENERATED by networks/simroach2/make_gains.py from bodies/simroach2/generated/tuning.yaml",
        "# and the joint limits of bodies/simroach2/simroach2.urdf -- do not edit by hand.",
        "version: 1",
        'doc: "Tuned PI joint-controller parameters of SimRoach2 (sns design tune), as network params."',
        "params:",
        f'  pi_C: "{pi.get("C", "5 nF")}"  # the controllers\' capacitance the tuning used',
    ]
    for j in mp.joints:
        d = joints[j]
        J = mp.model.joints[j]
        lines += [
            f"  {j}_kP: {float(d['k_P']):.6g}",
            f"  {j}_kI: {float(d['k_I']):.6g}",
            f'  {j}_gint: "{d["g_int"]}"',
            f"  {j}_min: {J.lower:.10g}  # rad",
            f"  {j}_max: {J.upper:.10g}",
        ]
    lines.append(f"  # stroke kinematics: stride {stride:g} cm, centres {CENTRE} cm, thorax {drop:g} cm "
                 "below its rest height (make_gains.py)")
    for leg in ("L1", "L2", "L3", "R1", "R2", "R3"):
        for j, (aep, pep) in stroke_angles(mp, leg, stride, CENTRE[leg[1]], drop).items():
            lines += [f"  {j}_aep: {aep:.6f}", f"  {j}_pep: {pep:.6f}"]
    lines.append(f"  # height control: leg length from {', '.join(HEIGHT_JOINTS)} about the stroke centre "
                 f"{HEIGHT_DROP:g} cm below the rest height (make_gains.py)")
    for leg in ("L1", "L2", "L3", "R1", "R2", "R3"):
        h = height_gains(mp, leg)
        ws = ", ".join(f"{j} {h['w_' + j]:.4f}" for j in HEIGHT_JOINTS)
        lines += [f"  # {leg}: dh/dθ (cm/rad) {ws}; S = {h['S']:.4f} cm",
                  *(f"  {leg}_hc_k{j}: {h['k_' + j]:.6f}" for j in HEIGHT_JOINTS if 'k_' + j in h),
                  f'  {leg}_hc_ref: "{h["ref"]:.6f} mV"',
                  f'  {leg}_hc_g: "{h["g_out"]:.6f} uS"  # per unit height_gain; err chain '
                  f'{h["s"]:.3f} mV/cm']
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Write the gains file (``--out``, default ``generated/gains.yaml``); 2 on a stroke out of
    reach."""
    import argparse

    from sns_compiler.fileio import atomic_write_text

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stride", type=float, default=STRIDE, help=f"stride (cm, default {STRIDE:g})")
    ap.add_argument("--drop", type=float, default=DROP,
                    help=f"thorax below its rest height when the strokes are solved (cm, default {DROP:g})")
    ap.add_argument("--out", type=Path, default=OUT, help="output file (default generated/gains.yaml)")
    a = ap.parse_args(argv)
    try:
        text = gains_yaml(a.stride, a.drop)
    except ValueError as e:
        print(f"make_gains: {e}", file=sys.stderr)
        return 2
    atomic_write_text(a.out, text)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
