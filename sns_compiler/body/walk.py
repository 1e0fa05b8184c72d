"""``sns walk``: SimRoach2 walking closed loop, with its recording, video and gait report.

    sns walk [NETWORK] [--body MAPPING|NAME] [--duration 5s] [--speed fast|slow] [--out DIR]
             [--no-video] [--param NAME=VALUE ...] [--record PATTERNS] [--record-every N]

The network and the body default to the shipped ones (:mod:`sns_compiler.resources`), so the
command works from any directory after a normal install.

Writes ``DIR/walk.npz`` (the closed-loop recording), ``DIR/walk.mp4`` (a camera following the
body), ``DIR/summary.json`` and the figures of the SimRoach2 paper's results: ``path.png`` (path
and speed, Fig. 10), ``attitude.png`` (pitch and roll with the cockroach's ±4° / ±7° bands,
Fig. 11), ``joints.png`` (AEP, PEP and Δθ per joint per leg, Figs. 12-14) and ``gait.png`` (the
stance bars, Fig. 15); prints the summary. Exit codes as ``sns run`` (3: the run failed).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import Loc, SNSError
from .gait import TRIPODS, joint_extremes, summarize

DEFAULT_BODY = "simroach2"  # a shipped body's name (sns_compiler.resources.resolve_body)
"""The body ``sns walk`` uses without ``--body``: a shipped body's name
(:func:`sns_compiler.resources.resolve_body`)."""
SPEEDS = {"fast": 0.0, "slow": 1.0}  # the network's 'slow' input (short stride)
"""``--speed`` -> the value of the network's ``slow`` input, as a multiple of the channel's scale
(0: full stride, 1: short stride)."""
TRANSIENT_S = 1.0  # the summary leaves out the first second (start-up)
"""The start-up time (s) the gait summary leaves out."""


def register(sub: Any) -> None:
    """Add the ``walk`` subcommand to the ``sns`` parser.

    Args:
        sub: the subparsers object of ``sns`` (``parser.add_subparsers()``).
    """
    p = sub.add_parser("walk", help="walk SimRoach2 closed loop; write the recording, a video and the "
                       "gait report")
    p.add_argument("network", nargs="?", default=None,
                   help="walking network (default: the shipped networks/simroach2/simroach2.yaml)")
    p.add_argument("--body", default=DEFAULT_BODY,
                   help="mapping file or a shipped body's name (default simroach2)")
    p.add_argument("--duration", default="5s", help="simulated time (default 5s)")
    p.add_argument("--speed", choices=sorted(SPEEDS), default="fast",
                   help="descending speed command: fast (full stride) or slow (short stride)")
    p.add_argument("--out", default="out/walk", help="output directory (default out/walk)")
    p.add_argument("--no-video", action="store_true", help="skip the mp4")
    p.add_argument("--video-size", metavar="WxH", help="frame size in pixels (default 320x240)")
    p.add_argument("--video-fps", type=float, default=30.0, help="frames per second (default 30)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="network parameter override (repeatable)")
    p.add_argument("--record", action="append", metavar="PATTERNS",
                   help="neurons recorded in walk.npz (default: all): name patterns as for 'sns run'")
    p.add_argument("--record-every", type=int, default=None,
                   help="sample every N neural steps (default: 1 ms; a multiple of the steps per "
                   "physics step)")
    p.set_defaults(func=cmd_walk)


def cmd_walk(args: Any) -> int:
    """``sns walk``: run the walking network on its body closed loop and report the gait.

    The network and body default to the shipped SimRoach2 ones. ``--speed slow`` drives the
    network's ``slow`` input (an error if it has none). Writes ``walk.npz``, ``walk.mp4`` (when
    ffmpeg is found and ``--no-video`` is not given; a note on stderr otherwise), ``summary.json``
    and the figures into ``--out`` (created if missing; see :func:`report`), then prints the
    summary.

    Args:
        args: the parsed command line (``network``, ``body``, ``duration``, ``speed``, ``out``,
            ``no_video``, ``video_size``, ``video_fps``, ``param``, ``record``, ``record_every``).

    Returns:
        The exit status: 0; :data:`sns_compiler.body.closed_loop.EXIT_FAILED` (3) when the run
        was stopped as failed (figures and summary are still written); 130 when interrupted.

    Raises:
        SNSError: a duration that is not positive, ``--record-every`` below 1, ``--param`` with
            a ``.snsc``, ``--speed slow`` for a network without a ``slow`` input, video flags
            with ``--no-video``, a frame rate outside 1 to 240 per s, or any problem in the
            network, the mapping or the output directory.
    """
    import sns_compiler as sns

    from .. import fileio
    from ..cliargs import parse_params, parse_quantity
    from ..names import select, split_patterns
    from ..resources import resolve_body, walking_network
    from .closed_loop import EXIT_FAILED, find_ffmpeg, run_closed_loop
    from .mapping import load_mapping

    duration = parse_quantity(args.duration, "time", "--duration")
    if not (duration > 0 and math.isfinite(duration)):
        raise SNSError.at(Loc("--duration"), f"--duration {args.duration!r} is not positive",
                          "a duration > 0")
    if args.record_every is not None and args.record_every < 1:
        raise SNSError.at(Loc("--record-every"), f"--record-every {args.record_every} is not a positive "
                          "number of steps", "an integer >= 1")
    params = parse_params(args.param) if args.param else None
    mp = load_mapping(resolve_body(args.body, "--body"))
    network = args.network if args.network is not None else walking_network()
    if params and str(network).endswith(".snsc"):
        raise SNSError.at(Loc("--param"), "--param does not apply to a compiled .snsc (its parameters were "
                          "fixed by 'sns compile')", "the network's YAML file, or no --param")
    net = sns.compile_file(network, params)
    patterns = split_patterns(args.record)
    record = [net.names[i] for i in select(net.names, patterns, "--record", "neuron",
                                           label="record pattern")] if patterns else None
    stimuli = list(net.meta.get("stimuli", []))
    if "slow" in net.input_names:
        value = SPEEDS[args.speed] * _scale(net, "slow")
        stimuli.append({"input": "slow", "kind": "constant", "value": value})
    elif args.speed != "fast":
        raise SNSError.at(Loc("--speed"), "the network has no 'slow' input",
                          "a network with a 'slow' input channel")
    out = fileio.output_directory(args.out)  # created if missing, as --help says
    video = None if args.no_video or find_ffmpeg() is None else out / "walk.mp4"
    if not args.no_video and video is None:
        print("walk: no video (ffmpeg not found: install the 'video' extra, imageio-ffmpeg)", file=sys.stderr)
    from .closed_loop import _video_size

    size = _video_size(args.video_size)
    if args.no_video and (args.video_size or args.video_fps != 30.0):
        raise SNSError.at(Loc("--no-video"), "--video-size and --video-fps apply to the video, which "
                          "--no-video turns off", "one or the other")
    if not (0 < args.video_fps <= 240):
        raise SNSError.at(Loc("--video-fps"), f"--video-fps {args.video_fps:g} is out of range",
                          "1 to 240 frames per s")
    res = run_closed_loop(net, mp, duration, out=out / "walk.npz", video=video, progress=True,
                          stimuli=stimuli, record=record, record_every=args.record_every,
                          video_size=size, video_fps=args.video_fps)
    summary = report(res.data, mp, out, res)
    _print_summary(summary)
    if res.failure is not None:
        return EXIT_FAILED
    return 130 if res.interrupted else 0


def _scale(net: Any, name: str) -> float:
    return float(net.ch_scale[net.input_index(name)])


def report(data: dict[str, np.ndarray], mp: Any, out: Path, res: Any = None) -> dict[str, Any]:
    """Write the gait figures and ``summary.json`` of a closed-loop run into ``out``.

    The figures follow the SimRoach2 paper (Rubeo, Szczecinski & Quinn 2018, *Appl. Sci.*
    8(1):6): ``path.png`` (path and forward speed, Fig. 10), ``attitude.png`` (pitch and roll,
    Fig. 11), ``joints.png`` (AEP and PEP per joint, Figs. 12-14) and ``gait.png`` (stance bars,
    Fig. 15).

    Args:
        data: the body arrays of :attr:`sns_compiler.body.closed_loop.RunResult.data` (``t`` in
            s, ``base_pos`` in cm, ``q`` in rad, ``stuck`` per foot).
        mp: the body's :class:`sns_compiler.body.mapping.Mapping` (joint and foot names).
        out: an existing directory.
        res: the :class:`sns_compiler.body.closed_loop.RunResult`, for the failure, the
            foot-force-cap saturations and the real-time factors; optional.

    Returns:
        The summary as written: simulated time (s), failure, real-time factors and, for runs
        longer than :data:`TRANSIENT_S` + 0.2 s, the gait measures after the transient (speed
        and distance in cm/s and cm, stepping frequency in Hz, duty factor, phase against L1,
        roll and pitch ranges in degrees, thorax height mean, min and max in cm), and per joint
        the number of steps and the mean AEP, PEP and their difference (rad).
    """
    feet = [f.name for f in mp.feet]
    t = np.asarray(data["t"])
    summary: dict[str, Any] = {
        "simulated_s": float(t[-1]) if len(t) else 0.0,
        "failure": getattr(res, "failure", None),
        "foot_cap_saturations": int(getattr(res, "saturations", 0)),
        "real_time_factor_cpu": float(getattr(res, "cpu_real_time_factor", math.nan)),
        "real_time_factor_wall": float(getattr(res, "real_time_factor", math.nan)),
    }
    if len(t) and t[-1] > TRANSIENT_S + 0.2:
        g = summarize(data, feet, t0=TRANSIENT_S)
        summary.update(
            speed_cm_s=g.speed, distance_cm=g.distance, lateral_drift_cm=g.lateral_drift,
            stepping_frequency_hz=g.frequency, duty_factor=g.duty, phase_vs_L1=g.phase,
            tripod_error=g.tripod_error, roll_deg=list(g.roll), pitch_deg=list(g.pitch),
        )
        h = thorax_height(data, mp)[t >= TRANSIENT_S]
        summary["thorax_height_cm"] = [float(h.mean()), float(h.min()), float(h.max())]
    else:
        summary["note"] = f"shorter than the {TRANSIENT_S:g} s transient: no gait measures"
    joints = _aep_pep(data, mp, feet)
    summary["joints"] = joints
    _figures(data, mp, feet, joints, out)
    from .. import fileio

    fileio.atomic_write_text(out / "summary.json", json.dumps(summary, indent=1, default=_num) + "\n")
    return summary


def thorax_height(data: dict[str, np.ndarray], mp: Any) -> np.ndarray:
    """Height (cm) above the ground of the thorax frame's origin (the root link's frame, whose
    rest height is 1.2 cm on SimRoach2), per recorded sample: the recorded base position is the
    root link's centre of mass, ``p − R·c`` with ``c`` that COM in the link frame and ``R`` the
    base orientation.

    Args:
        data: ``base_pos`` (cm) and ``base_orn`` (quaternion xyzw) per sample.
        mp: the body's mapping (its URDF model's root link and COM).
    """
    pos = np.asarray(data["base_pos"], dtype=float)
    q = np.asarray(data["base_orn"], dtype=float)
    c = np.asarray(mp.model.links[mp.model.root].com, dtype=float)
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    # third row of the rotation matrix of a unit quaternion (x, y, z, w)
    r31 = 2 * (x * z - w * y)
    r32 = 2 * (y * z + w * x)
    r33 = 1 - 2 * (x * x + y * y)
    return pos[:, 2] - (r31 * c[0] + r32 * c[1] + r33 * c[2])


def _num(x: Any) -> Any:
    return float(x) if isinstance(x, np.floating | np.integer) else str(x)


def _aep_pep(data, mp, feet) -> dict[str, dict[str, float]]:
    t = np.asarray(data["t"])
    q = np.asarray(data["q"])
    out = {}
    for i, leg in enumerate(feet):
        for k, j in enumerate(mp.joints):
            if not j.startswith(leg + "_"):
                continue
            aep, pep = joint_extremes(t, q[:, k], np.asarray(data["stuck"])[:, i])
            keep = aep.size > 0
            out[j] = {
                "steps": int(aep.size),
                "aep_mean": float(aep.mean()) if keep else math.nan,
                "aep_sd": float(aep.std()) if keep else math.nan,
                "pep_mean": float(pep.mean()) if keep else math.nan,
                "pep_sd": float(pep.std()) if keep else math.nan,
                "dtheta_mean": float((pep - aep).mean()) if keep else math.nan,
            }
    return out


def _figures(data, mp, feet, joints, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import fileio
    from .gait import euler_roll_pitch

    t = np.asarray(data["t"])
    pos = np.asarray(data["base_pos"])
    # Fig. 10: path and speed
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.6))
    ax[0].plot(pos[:, 0], pos[:, 1], lw=1)
    ax[0].set_xlabel("x (cm)")
    ax[0].set_ylabel("y (cm)")
    ax[0].set_title("path of the thorax")
    ax[0].set_aspect("equal", adjustable="datalim")
    if len(t) > 20:
        win = max(1, int(round(0.1 / max(t[1] - t[0], 1e-9))))
        v = (pos[win:, 0] - pos[:-win, 0]) / (t[win:] - t[:-win])
        ax[1].plot(t[win:], v, lw=1)
    ax[1].axhspan(18, 22, color="0.9", label="target 18-22 cm/s")
    ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("forward speed (cm/s, 0.1 s window)")
    ax[1].legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fileio.save_figure(fig, out / "path.png", dpi=110)
    plt.close(fig)
    # Fig. 11: attitude
    roll, pitch = euler_roll_pitch(np.asarray(data["base_orn"]))
    fig, ax = plt.subplots(2, 1, figsize=(8, 4.4), sharex=True)
    for a, y, band, name in ((ax[0], pitch, 4, "pitch"), (ax[1], roll, 7, "roll")):
        a.plot(t, np.degrees(y), lw=1)
        a.axhspan(-band, band, color="0.9", label=f"cockroach ±{band}°")
        a.set_ylabel(f"{name} (deg)")
        a.legend(loc="upper right", fontsize=8)
    ax[1].set_xlabel("t (s)")
    fig.tight_layout()
    fileio.save_figure(fig, out / "attitude.png", dpi=110)
    plt.close(fig)
    # Figs. 12-14: AEP, PEP per joint per leg
    fig, axs = plt.subplots(1, 3, figsize=(12, 3.8), sharey=True)
    for a, pos_name in zip(axs, ("1", "2", "3"), strict=True):
        names = [j for j in mp.joints if j[1] == pos_name and j[0] == "L"]
        x = np.arange(len(names))
        for side, off, mk in (("L", -0.12, "o"), ("R", 0.12, "s")):
            js = [side + n[1:] for n in names]
            aep = [joints[j]["aep_mean"] for j in js]
            pep = [joints[j]["pep_mean"] for j in js]
            a.plot(x + off, aep, mk, color="C0", label=f"AEP {side}")
            a.plot(x + off, pep, mk, color="C3", label=f"PEP {side}")
            for xi, y0, y1 in zip(x + off, aep, pep, strict=True):
                a.plot([xi, xi], [y0, y1], color="0.6", lw=1)
        a.set_xticks(x, [n.split("_")[1] for n in names])
        a.set_title({"1": "front legs", "2": "middle legs", "3": "hind legs"}[pos_name])
    axs[0].set_ylabel("joint angle at AEP / PEP (rad)")
    axs[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fileio.save_figure(fig, out / "joints.png", dpi=110)
    plt.close(fig)
    # Fig. 15: gait diagram
    stuck = np.asarray(data["stuck"])
    order = [f for tri in TRIPODS for f in tri if f in feet]
    fig, ax = plt.subplots(figsize=(9, 2.8))
    for row, f in enumerate(order):
        i = feet.index(f)
        s = stuck[:, i].astype(bool)
        edges = np.flatnonzero(np.diff(np.r_[False, s, False].astype(np.int8)))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            ax.broken_barh([(t[a], t[min(b, len(t) - 1)] - t[a])], (row - 0.4, 0.8),
                           color="C0" if f in TRIPODS[0] else "C1")
    ax.set_yticks(range(len(order)), order)
    ax.invert_yaxis()
    ax.set_xlabel("t (s)")
    ax.set_title("stance (foot stuck): tripods {L1, R2, L3} and {R1, L2, R3}")
    fig.tight_layout()
    fileio.save_figure(fig, out / "gait.png", dpi=110)
    plt.close(fig)


def _print_summary(s: dict[str, Any], stream=None) -> None:
    stream = stream or sys.stdout
    p = lambda *a: print(*a, file=stream)  # noqa: E731
    p(f"walk: {s['simulated_s']:.2f} s simulated; real-time factor {s['real_time_factor_cpu']:.2f} (CPU), "
      f"{s['real_time_factor_wall']:.2f} (wall); foot-force-cap saturations {s['foot_cap_saturations']}")
    if s.get("failure"):
        p(f"  FAILED: {s['failure']}")
    if "speed_cm_s" in s:
        p(f"  speed {s['speed_cm_s']:.2f} cm/s over t >= {TRANSIENT_S:g} s (distance "
          f"{s['distance_cm']:.2f} cm, lateral drift {s['lateral_drift_cm']:.2f} cm)")
        freq = s["stepping_frequency_hz"]
        p("  stepping frequency (Hz): " + ", ".join(f"{k} {v:.1f}" for k, v in freq.items()))
        p("  duty factor: " + ", ".join(f"{k} {v:.2f}" for k, v in s["duty_factor"].items()))
        p("  phase vs L1 (tripod: L1, R2, L3 at 0; R1, L2, R3 at 0.5): "
          + ", ".join(f"{k} {v:.2f}" for k, v in s["phase_vs_L1"].items())
          + f"; largest tripod error {s['tripod_error']:.2f}")
        p(f"  pitch {s['pitch_deg'][0]:.1f}..{s['pitch_deg'][1]:.1f} deg (cockroach ±4), roll "
          f"{s['roll_deg'][0]:.1f}..{s['roll_deg'][1]:.1f} deg (±7)")
        if "thorax_height_cm" in s:
            h = s["thorax_height_cm"]
            p(f"  thorax height {h[0]:.3f} cm mean ({h[1]:.3f}..{h[2]:.3f}; rest 1.2)")
    elif "note" in s:
        p("  " + s["note"])
