"""A scripted tripod gait through the tuned joint controllers: a body-level test, not a walk.

:func:`tripod_network` writes a network (YAML) with one library PI controller
(``networks/lib/pi_controller.yaml``) per actuated joint, with the gains ``sns design tune``
wrote (``generated/tuning.yaml`` beside the mapping's parameter file), named as the mapping
binds them (``leg_<leg>.<joint>.{pp, mn_pos, mn_neg}``). Each joint's commanded position is a
sine (an input channel per joint); each leg's stance neuron is driven by a square wave in phase
with its retraction, so the foot rule sticks the foot in stance and releases it in swing. The
tripods {L1, R2, L3} and {R1, L2, R3} are half a cycle apart.

Per leg, over one cycle of period T (phase 0 at the start of stance):

* ThC1 (protraction/retraction): θ = a·cos(2π·t/T): from +a (front) to −a during stance;
* CTr (levation/depression): θ = −b·sin(2π·t/T): depressed in stance, levated in swing;
* every other joint: held at its rest angle (0);
* or, with ``stride``, a straight stroke: every joint of the leg moves as
  θ = θ_mid + θ_half·cos(2π·t/T) between its AEP and PEP angles (:func:`stroke_angles`: the
  tarsus stride/2 ahead of and behind its rest position along the body axis, with the thorax
  at its rest height or ``drop`` cm below it), and CTr adds the same −b·sin(2π·t/T). ThC1
  alone sweeps the feet along arcs that the three legs of a tripod cannot follow together
  (±0.2 rad moves the hind tarsus 0.61 cm forward and 0.73 cm sideways, the middle one 0.54 cm
  forward, the front one 0.22 cm forward and 0.26 cm inwards), so the stuck legs oppose each
  other;
* the integrators are held at zero in stance (the leg is then a closed chain through the
  ground, where integrators fight each other) and work in swing, where the tuning applies.

It exercises the whole closed loop (sensors, PI networks, muscles, sticky feet, the engine) with
a periodic load like walking, without the walking network, so that the loop's settings can be
compared with a fine-step reference (tests/body/test_fidelity.py).
"""

from __future__ import annotations

import math
from pathlib import Path

from ..resources import library_dir as _library_dir

LIB = _library_dir() / "pi_controller.yaml"
TRIPOD = {"L1": 0.0, "R2": 0.0, "L3": 0.0, "R1": 0.5, "L2": 0.5, "R3": 0.5}  # phase (cycles)


def tuned_gains(mapping) -> dict[str, dict]:
    """Per joint, the PI template parameters of the tuning (k_P, k_I, g_int, pi_params).

    Read from ``generated/tuning.yaml`` beside the mapping file: ``k_P`` and ``k_I`` as floats,
    ``g_int`` and every extra template parameter as quantity strings (``"0.5 uS"``).

    Raises:
        SNSError: tuning.yaml is missing or invalid (run ``sns design tune``).
        KeyError: a joint of the mapping has no entry in it.
    """
    from ..design.common import TuningFile, read_yaml

    gen = Path(mapping.file).parent / "generated" / "tuning.yaml"
    data = read_yaml(gen, "tuning.yaml", TuningFile)
    out = {}
    for j in mapping.joints:
        d = data["joints"][j]
        out[j] = {"k_P": float(d["k_P"]), "k_I": float(d["k_I"]), "g_int": str(d["g_int"]),
                  **{k: str(v) for k, v in (d.get("pi_params") or {}).items()}}
    return out


def stroke_angles(mapping, leg: str, stride: float, centre: float = 0.0,
                  drop: float = 0.0) -> dict[str, tuple[float, float]]:
    """Per joint of ``leg``: (angle at the AEP, angle at the PEP), rad, of a straight stroke.

    The tarsus ``centre`` ± ``stride``/2 cm along the body's x axis from its rest position and
    ``drop`` cm above it in the body frame (the thorax ``drop`` cm lower than at rest); bounded
    least squares over the leg's joints within their limits, with a small pull (0.02 cm/rad)
    towards the rest posture (as ``networks/simroach2/make_gains.py`` solves its strokes).

    Raises:
        ValueError: a stroke end lies more than 0.01 cm out of the leg's reach.
    """
    import numpy as np
    from scipy.optimize import least_squares

    m = mapping.model
    joints = [j for j in mapping.joints if j.startswith(leg + "_")]
    foot = f"{leg}_tarsus"
    p0 = m.point(foot)
    lo = [m.joints[j].lower for j in joints]
    hi = [m.joints[j].upper for j in joints]
    ends = []
    for dx in (centre + stride / 2, centre - stride / 2):
        target = p0 + np.array([dx, 0.0, drop])

        def residual(x, target=target):
            return np.concatenate([m.point(foot, q=dict(zip(joints, x, strict=True))) - target, 0.02 * x])

        sol = least_squares(residual, np.zeros(len(joints)), bounds=(lo, hi), xtol=1e-12, ftol=1e-12)
        if float(np.linalg.norm(sol.fun[:3])) > 0.01:
            raise ValueError(f"{leg}: a stroke end {dx:+.3f} cm from the rest foot is out of reach")
        ends.append(sol.x)
    return {j: (float(ends[0][i]), float(ends[1][i])) for i, j in enumerate(joints)}


def tripod_network(mapping, frequency_hz: float, amplitude: float = 0.25, lift: float = 0.3,
                   duration_ms: float = 5000.0, stride: float | None = None,
                   centre: dict[str, float] | None = None, drop: float = 0.0) -> str:
    """YAML text of the scripted tripod network for the body of ``mapping``.

    Args:
        mapping: the body's loaded mapping (:func:`sns_compiler.body.mapping.load_mapping`).
        frequency_hz: stepping frequency (Hz).
        amplitude: ThC1 half-stroke (rad).
        lift: CTr levation in swing (rad).
        duration_ms: the network's ``simulation.duration`` (ms); its ``dt`` is the mapping's
            neural step.
        stride: None: the stroke is ThC1 alone (±``amplitude``), every other joint at rest.
            A length (cm): every joint of a leg follows the straight stroke of
            :func:`stroke_angles` (linear in joint space between its AEP and PEP angles), and
            ``amplitude`` is unused.
        centre: per leg, the stroke's centre ahead of the rest foot (cm; default 0).
        drop: how much lower than its rest height (cm) the thorax is taken to walk when the
            stroke is solved (:func:`stroke_angles`). The scripted gait's stance legs do not hold
            the 1.2 cm rest height (the thorax walks at 0.85-1.0 cm); a stroke solved at the rest
            height then commands postures the stuck legs cannot reach together. Measured (5 s,
            default settings, stride 0.5 cm, 10 Hz, t >= 1 s): drop 0 -> 2.3 cm/s, 0.1 -> 3.0,
            0.2 -> 7.8, 0.3 -> 8.0.

    Returns:
        The network file's text, to be written and loaded like any network.

    Raises:
        SNSError, KeyError: as :func:`tuned_gains`.
        ValueError: as :func:`stroke_angles`.
    """
    gains = tuned_gains(mapping)
    period = 1000.0 / frequency_hz  # ms
    legs: dict[str, list[str]] = {}
    for j in mapping.joints:
        legs.setdefault(j.split("_")[0], []).append(j)
    lines = [
        "# GENERATED by sns_compiler.body.scripted_gait -- a scripted tripod test gait.",
        "version: 1",
        f'doc: "Scripted tripod at {frequency_hz:g} Hz through the tuned PI controllers."',
        f"imports: [{LIB.as_posix()}]",
        "neuron_types:",
        '  plain: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}',
        "synapse_types:",
        '  reset: {dE: "160 mV", g_max: "transmission(k=1)"}',
        "templates:",
    ]
    for leg, joints in legs.items():  # one template per leg: each joint has its own gains
        lines += [f"  leg_{leg}:", "    neurons:", "      load: {type: plain}",
                  "      contact: {type: plain}", "      stance: {type: plain}", "    instances:"]
        for j in joints:
            J = mapping.model.joints[j]
            g = gains[j]
            params = {"theta_min": f"{J.lower:.10g}", "theta_max": f"{J.upper:.10g}",
                      "k_P": f"{g['k_P']:.10g}", "k_I": f"{g['k_I']:.10g}", "g_int": f'"{g["g_int"]}"'}
            params.update({k: f'"{v}"' for k, v in g.items() if k not in ("k_P", "k_I", "g_int")})
            ptxt = ", ".join(f"{k}: {v}" for k, v in params.items())
            name = j.split("_", 1)[1].lower()
            lines.append(f"      {name}: {{template: pi_controller, params: {{{ptxt}}}}}")
        # in stance the leg is a closed chain through the ground: the integrators would fight
        # each other (and wind up), so the stance neuron holds them at zero (the 'reset' port)
        lines.append("    synapses:")
        lines += [f"      - {{from: stance, to: {j.split('_', 1)[1].lower()}.reset, type: reset}}"
                  for j in joints]
        lines += ["    ports:", "      stance: {dir: in, neuron: stance}"]
        for j in joints:
            jn = j.split("_", 1)[1].lower()
            lines.append(f"      {jn}_cp: {{dir: in, neuron: {jn}.cp}}")
    lines.append("instances:")
    lines += [f"  leg_{leg}: {{template: leg_{leg}}}" for leg in legs]
    inputs, stimuli = [], []
    for leg, joints in legs.items():
        phase = TRIPOD[leg] * 2 * math.pi
        A = {j: 20.0 / (mapping.model.joints[j].upper - mapping.model.joints[j].lower) for j in joints}
        thc1, ctr = f"{leg}_ThC1", f"{leg}_CTr"  # A: nA/rad, G_m·R/(θmax − θmin) as the sensor
        f = f'frequency: "{frequency_hz:g} Hz"'
        if stride is None:
            strokes = {thc1: (amplitude, -amplitude)}
        else:
            strokes = stroke_angles(mapping, leg, stride, (centre or {}).get(leg, 0.0), drop)
        for j, (aep, pep) in strokes.items():  # θ = mid + half·cos: the AEP at stance start
            mid, half = 0.5 * (aep + pep), 0.5 * (aep - pep)
            inputs.append(f"  cmd_{j}: {{targets: [leg_{leg}.{j.split('_', 1)[1].lower()}_cp]}}")
            stimuli.append(f'  - {{input: cmd_{j}, kind: sine, amplitude: "{A[j] * half:.10g} nA", '
                           f'offset: "{A[j] * mid:.10g} nA", {f}, phase: {phase + math.pi / 2:.10g}}}')
        if ctr not in strokes:
            inputs.append(f"  cmd_{ctr}: {{targets: [leg_{leg}.ctr_cp]}}")
        stimuli.append(f'  - {{input: cmd_{ctr}, kind: sine, amplitude: "{-A[ctr] * lift:.10g} nA", '
                       f"{f}, phase: {phase:.10g}}}")
        inputs.append(f"  stance_{leg}: {{targets: [leg_{leg}.stance]}}")
        start = (-TRIPOD[leg] * period) % period
        stimuli.append(f'  - {{input: stance_{leg}, kind: pulse, value: "20 nA", start: "{start:.10g} ms", '
                       f'width: "{period / 2:.10g} ms", period: "{period:.10g} ms"}}')
    lines += ["inputs:", *inputs, "stimuli:", *stimuli]
    lines.append(f'simulation: {{dt: "{mapping.dt_neural:g} ms", duration: "{duration_ms:g} ms"}}')
    return "\n".join(lines) + "\n"
