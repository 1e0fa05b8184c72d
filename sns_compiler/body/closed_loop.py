"""Step a network and a body together; record; write an .npz atomically; optional video.

One physics step (dt_physics, from the mapping) is:

1. sensors → ``sim.I_ext`` (joint angle I = A·clip(θ) + B, foot load, foot contact);
2. ``sim.advance(k)``: k = dt_physics/dt_neural neural steps with those currents held;
3. motor-neuron voltages ``sim.V`` → muscles (eqs. 1-3) and passive elements (eq. 4) → torques;
4. the foot rule sticks or releases tarsi;
5. ``stepSimulation``.

Every ``record_every`` physics steps the state is written into preallocated arrays: time, base
position and orientation, joint angles and speeds, commanded torques, muscle tensions,
activations and motor-neuron voltages, foot loads, contact forces and stick states, and the
membrane potentials of the recorded neurons. The file is a :class:`sns_compiler.recording.Recording`
(docs/recording.md: one format for open and closed loop, time in ms). On KeyboardInterrupt the
run stops and what was recorded is saved (``interrupted = True``).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from numba import njit

from .. import fileio
from ..errors import Loc, SNSError
from .mapping import Mapping, load_mapping
from .video import VideoWriter, find_ffmpeg, has_h264  # noqa: F401 - (find_ffmpeg, has_h264: the API)

CONTACT_TOL = 1e-3  # cm: a tarsus within 10 µm of the ground touches it
"""How close (cm) a free foot's centre may be to resting on the ground and still count as
touching it: 1e-3 cm = 10 µm."""


_KIND = {"joint_angle": 0, "load": 1, "contact": 2}


@njit(cache=True)
def sensor_currents(code, target, neuron, A, B, lo, hi, cur, q, loads, touching, I):
    """Write the mapping's sensor currents into ``I`` (nA): every sensed neuron is first set to
    0, then each sensor adds A·clip(θ, lo, hi) + B (joint angle), A·load + B (load) or its
    current while the foot touches (contact)."""
    for k in range(code.shape[0]):
        I[neuron[k]] = 0.0
    for k in range(code.shape[0]):
        t = target[k]
        c = code[k]
        if c == 0:
            x = q[t]
            if x < lo[k]:
                x = lo[k]
            elif x > hi[k]:
                x = hi[k]
            I[neuron[k]] += A[k] * x + B[k]
        elif c == 1:
            I[neuron[k]] += A[k] * loads[t] + B[k]
        elif touching[t]:
            I[neuron[k]] += cur[k]


CHECK_EVERY_S = 1e-3
"""How often (s of simulated time) a closed-loop run checks for a flip, the thorax leaving its
height band or a non-finite state (at least once per recorded sample)."""
EXIT_FAILED = 3
"""Exit status of a closed-loop run stopped as failed (flip, height band, non-finite state)."""


@njit(cache=True)
def gather(src, idx, out):  # pragma: no cover - compiled
    """out = src[idx] (one compiled call: np.take with ``out`` costs ~1.5 µs)."""
    for i in range(idx.shape[0]):
        out[i] = src[idx[i]]


@njit(inline="always")
def _finite(x):  # pragma: no cover - compiled
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@njit(cache=True)
def all_finite(a, b, c):  # pragma: no cover - compiled
    """Whether every value of the three 1-d float arrays is finite (no NaN, no ±inf)."""
    return _finite(a) and _finite(b) and _finite(c)


@njit(cache=True)
def foot_state(contact, cforce, stuck, cap, loads, touching):
    """Loads (dyn) and touching of every foot from ground contact forces and stick-constraint
    forces; returns (number of feet with a stick constraint at its force cap on some axis,
    whether every foot touches). A stuck foot touches; its load is |F_z| of its constraint."""
    saturated = 0
    all_touch = True
    for i in range(contact.shape[0]):
        loads[i] = contact[i] + abs(cforce[i, 2])
        t = contact[i] > 0.0 or stuck[i]
        touching[i] = t
        if not t:
            all_touch = False
        if stuck[i] and (abs(cforce[i, 0]) >= cap or abs(cforce[i, 1]) >= cap or abs(cforce[i, 2]) >= cap):
            saturated += 1
    return saturated, all_touch


@njit(cache=True)
def foot_rule_changes(V, nrn, foot, above, below, any_contact, touching, stuck, change):
    """Foot rule: ``change[r]`` = 1 to stick foot r, -1 to release it, 0 to leave it; returns
    how many change."""
    n = 0
    for r in range(nrn.shape[0]):
        v = V[nrn[r]]
        f = foot[r]
        c = 0
        if not stuck[f]:
            if v > above[r] and (any_contact[r] or touching[f]):
                c = 1
        elif v < below[r]:
            c = -1
        change[r] = c
        if c != 0:
            n += 1
    return n


@dataclass
class RunResult:
    """What :func:`run_closed_loop` returns.

    Attributes:
        data: the body recorder's arrays as the body works (``t`` in s; the other arrays in the
            units of :class:`BodyRecorder`); gait analysis reads them.
        steps: physics steps taken.
        sim_time: simulated time (s).
        wall_time: wall-clock time of the loop (s).
        interrupted: stopped by SIGINT or SIGTERM.
        out: the recording file written, or None.
        video: the video file written, or None.
        info: ``n_neurons`` and ``substeps`` (neural steps per physics step).
        failure: why the run was stopped as failed, or None.
        cpu_time: thread CPU time of the loop (s).
        saturations: foot-steps with a stick constraint at its force cap.
        recording: the run in the recording format
            (:class:`sns_compiler.recording.Recording`, docs/recording.md: ``t`` in ms, neuron
            traces, units), which is what ``out`` holds.
    """

    data: dict[str, np.ndarray]
    steps: int
    sim_time: float  # s
    wall_time: float  # s
    interrupted: bool = False
    out: Path | None = None
    video: Path | None = None
    info: dict[str, Any] = field(default_factory=dict)
    failure: str | None = None  # why the run was stopped as failed, or None
    cpu_time: float = math.nan  # s, thread CPU time of the loop
    saturations: int = 0  # foot-steps with a stick constraint at its force cap
    #: the run in the recording format (t in ms; neuron traces and body state), as written to ``out``
    recording: Any = None

    @property
    def real_time_factor(self) -> float:
        """Simulated over wall-clock time."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf

    @property
    def cpu_real_time_factor(self) -> float:
        """Simulated over thread CPU time (independent of other load on the machine)."""
        return self.sim_time / self.cpu_time if self.cpu_time > 0 else math.inf


class Binding:
    """The neuron indices a mapping names, in a compiled network: ``mn`` (motor neuron per
    muscle, -1 for none), ``sensor`` (per sensor) and ``foot`` (stance neuron per foot, -1 for
    none).

    Raises:
        SNSError: at the mapping's position of a neuron name that is not in the network.
    """

    def __init__(self, mapping: Mapping, net: Any):
        def idx(name: str) -> int:
            try:
                return int(net.neuron_index(name))
            except SNSError as exc:
                loc = mapping.neuron_locs.get(name, Loc(mapping.file))
                d = exc.diagnostics[0]
                raise SNSError.at(loc, d.message, d.expected or "a neuron of the network", *d.notes) from None

        self.mn = np.array(
            [idx(m.motor_neuron) if m.motor_neuron else -1 for m in mapping.muscles], dtype=np.int64
        )
        self.sensor = np.array([idx(s.neuron) for s in mapping.sensors], dtype=np.int64)
        self.foot = np.array([idx(f.neuron) if f.neuron else -1 for f in mapping.feet], dtype=np.int64)


class ClosedLoop:
    """A network simulator bound to a musculoskeletal body through a mapping: one
    :meth:`step` is one physics step (module docstring).

    Args:
        mapping: the body mapping (neuron names, sensors, feet, time steps).
        sim: a simulator of the network (``.net``, ``.dt`` in ms, ``.I_ext`` in nA, ``.V`` in
            mV, ``.advance(k)``) whose step is the mapping's neural step.
        fixed_base: hold the thorax fixed in space.
        base_height: start height (cm) of the base link frame; default: feet on the ground.

    Raises:
        SNSError: a simulator step other than the mapping's neural step, or a mapping neuron
            that is not in the network.
    """

    def __init__(
        self, mapping: Mapping, sim: Any, fixed_base: bool = False, base_height: float | None = None
    ):
        self.mapping = mapping
        self.sim = sim
        if abs(sim.dt - mapping.dt_neural) > 1e-12 * mapping.dt_neural:
            raise SNSError.at(
                Loc(mapping.file),
                f"simulator dt {sim.dt} ms differs from the mapping's neural step {mapping.dt_neural} ms",
                "the same neural step",
            )
        self.bind = Binding(mapping, sim.net)
        self.body = mapping.build_body(fixed_base=fixed_base, base_height=base_height)
        self.world = self.body.world
        w = self.world
        self.foot_order = [w.foot_names.index(f.name) for f in mapping.feet]
        self.joint_pos = {j: i for i, j in enumerate(mapping.joints)}
        n_m = len(mapping.muscles)
        self.V_m = np.full(n_m, mapping.motor_rest)
        self._has_mn = self.bind.mn >= 0
        self._mn = self.bind.mn[self._has_mn]
        self._all_mn = bool(self._has_mn.all())
        rules = [(k, f) for k, f in enumerate(mapping.feet) if self.bind.foot[k] >= 0]
        self._n_rule = len(rules)
        self._rule_nrn = np.array([self.bind.foot[k] for k, _ in rules], dtype=np.int64)
        self._rule_foot = np.array([w.foot_names.index(f.name) for _, f in rules], dtype=np.int64)
        self._rule_name = [f.name for _, f in rules]
        self._rule_above = np.array([f.stick_above for _, f in rules], dtype=float)
        self._rule_below = np.array([f.release_below for _, f in rules], dtype=float)
        self._rule_any = np.array([f.contact == "any" for _, f in rules], dtype=bool)
        self._rule_change = np.zeros(self._n_rule, dtype=np.int64)
        s = mapping.sensors
        self._s_kind = [x.kind for x in s]
        self._s_target = [
            self.joint_pos[x.target] if x.kind == "joint_angle" else w.foot_names.index(x.target) for x in s
        ]
        self._s_A = np.array([x.A for x in s])
        self._s_B = np.array([x.B for x in s])
        self._s_lo = np.array([x.lo for x in s])
        self._s_hi = np.array([x.hi for x in s])
        self._s_cur = np.array([x.current for x in s])
        self._s_code = np.array([_KIND[k] for k in self._s_kind], dtype=np.int64)
        self._s_tgt = np.array(self._s_target, dtype=np.int64)
        self._need_feet = any(k != "joint_angle" for k in self._s_kind) or any(f.neuron for f in mapping.feet)
        self.loads = np.zeros(len(w.foot_names))
        self.contact = np.zeros(len(w.foot_names))
        self.touching = np.zeros(len(w.foot_names), dtype=bool)
        self._cforce = np.zeros((len(w.foot_names), 3))
        # a stick constraint at its force cap (per axis) is saturated: the foot slips
        self._cap_sat = w.settings.foot_max_force * (1.0 - 1e-6)
        self.saturations = 0  # foot-steps with a stick constraint at its cap

    def sense(self) -> None:
        """Joint angles, and where the mapping needs them, foot loads and touching.

        A stuck foot touches, and its load is the vertical force of its stick constraint (its
        ground contact is off); a free foot's load is the ground's normal force, and it touches
        when that is positive or its centre is within CONTACT_TOL of resting on the ground.
        The engine is asked for contact points and foot heights only while some foot is free."""
        w = self.world
        q, _ = w.read_joints()
        if self._need_feet:
            w.contact_forces(self.contact)
            w.constraint_forces(self._cforce)
            sat, all_touch = foot_state(self.contact, self._cforce, w.stuck_mask, self._cap_sat,
                                        self.loads, self.touching)
            self.saturations += sat
            if not all_touch:
                z = w.foot_positions()[:, 2]
                self.touching |= z <= w.foot_radius + CONTACT_TOL
        sensor_currents(self._s_code, self._s_tgt, self.bind.sensor, self._s_A, self._s_B,
                        self._s_lo, self._s_hi, self._s_cur, q, self.loads, self.touching,
                        self.sim.I_ext)

    def feet_rule(self) -> None:
        """Stick a free foot whose stance neuron is above ``stick_above`` (and that touches the
        ground, with ``contact: touching``); release a stuck one below ``release_below``."""
        if self._n_rule == 0:
            return
        w = self.world
        ch = self._rule_change
        if foot_rule_changes(self.sim.V, self._rule_nrn, self._rule_foot, self._rule_above,
                             self._rule_below, self._rule_any, self.touching, w.stuck_mask, ch):
            for r in range(self._n_rule):
                if ch[r] > 0:
                    w.stick(self._rule_name[r])
                elif ch[r] < 0:
                    w.release(self._rule_name[r])

    def step(self) -> None:
        """One physics step: sense, k neural steps, motor-neuron voltages to muscles, foot
        rule, torques (one fused compiled call), stepSimulation."""
        self.sense()
        self.sim.advance(self.mapping.substeps)
        V = self.sim.V
        if self._all_mn:
            gather(V, self._mn, self.V_m)
        else:
            self.V_m[self._has_mn] = V[self._mn]
        self.feet_rule()
        self.body.step(self.V_m)

    def step_profiled(self, acc: np.ndarray) -> None:
        """:meth:`step`, adding the thread CPU time (s) of its sections into ``acc``: [0] glue
        (sensing, motor-neuron gather, foot rule, torques), [1] neural, [2] engine."""
        t0 = time.thread_time()
        self.sense()
        t1 = time.thread_time()
        self.sim.advance(self.mapping.substeps)
        t2 = time.thread_time()
        if self._all_mn:
            gather(self.sim.V, self._mn, self.V_m)
        else:
            self.V_m[self._has_mn] = self.sim.V[self._mn]
        self.feet_rule()
        self.body.compute_torques(self.V_m)
        self.world.apply_torques(self.body.tau)
        t3 = time.thread_time()
        self.world.step()
        t4 = time.thread_time()
        acc[0] += (t1 - t0) + (t3 - t2)
        acc[1] += t2 - t1
        acc[2] += t4 - t3

    def check(self) -> str | None:
        """Why the run must stop (body flipped, thorax out of its height band, a non-finite
        state), or None."""
        w = self.world
        mp = self.mapping
        roll, pitch, z = w.tilt()
        if not (math.isfinite(roll) and math.isfinite(pitch) and math.isfinite(z)):
            return "the body's state is not finite"
        if abs(roll) > mp.max_tilt or abs(pitch) > mp.max_tilt:
            return (f"the body flipped: roll {math.degrees(roll):.1f} deg, pitch "
                    f"{math.degrees(pitch):.1f} deg (limit {math.degrees(mp.max_tilt):.0f} deg)")
        lo, hi = mp.height_band
        if not lo <= z <= hi:
            return f"the thorax left its height band: {z:.3f} cm (band {lo:g} to {hi:g} cm)"
        V = self.sim.V
        if all_finite(w.q, w.qd, V):  # (one compiled pass; which value, only when one is not)
            return None
        if not (np.isfinite(w.q).all() and np.isfinite(w.qd).all()):
            return f"joint '{w.joints[int(np.flatnonzero(~np.isfinite(w.q + w.qd))[0])]}' is not finite"
        if not np.isfinite(V).all():
            i = int(np.flatnonzero(~np.isfinite(V))[0])
            names = getattr(self.sim.net, "names", None)
            return f"neuron '{names[i] if names is not None else i}' is not finite"
        return None


class BodyRecorder:
    """Preallocated arrays of the body state, one row per :meth:`record` call (up to ``n_rec``):
    time (s), base position (cm) and orientation (quaternion xyzw), joint angles (rad) and
    speeds (rad/s), commanded torques (dyn·cm), muscle tensions and activations (dyn),
    motor-neuron voltages (mV), foot loads and ground contact forces (dyn), stick states."""

    def __init__(self, loop: ClosedLoop, n_rec: int, neurons: np.ndarray | None = None):
        """``neurons``: indices of the neurons whose membrane potentials (mV) are recorded too
        (``self.V``, one column each; none by default)."""
        self.loop = loop
        w, mp = loop.world, loop.mapping
        nj, nm, nf = w.n, len(mp.muscles), len(w.foot_names)
        self.n_rec = n_rec
        self.rows = 0
        self.neurons = np.zeros(0, dtype=np.int64) if neurons is None else np.asarray(neurons, dtype=np.int64)
        self.V = np.zeros((n_rec, len(self.neurons)))
        self.data = {
            "t": np.zeros(n_rec),
            "base_pos": np.zeros((n_rec, 3)),
            "base_orn": np.zeros((n_rec, 4)),
            "q": np.zeros((n_rec, nj)),
            "qd": np.zeros((n_rec, nj)),
            "torque": np.zeros((n_rec, nj)),
            "tension": np.zeros((n_rec, nm)),
            "activation": np.zeros((n_rec, nm)),
            "V_mn": np.zeros((n_rec, nm)),
            "foot_load": np.zeros((n_rec, nf)),
            "foot_contact": np.zeros((n_rec, nf)),
            "stuck": np.zeros((n_rec, nf), dtype=bool),
        }
        self.meta = {
            "joint_names": np.array(mp.joints),
            "muscle_names": np.array([m.name for m in mp.muscles]),
            "foot_names": np.array(w.foot_names),
        }

    def record(self) -> None:
        """Copy the current state of the loop into the next row (time from the world, in s);
        nothing once ``n_rec`` rows are full."""
        r = self.rows
        if r >= self.n_rec:
            return
        loop = self.loop
        w, body, d = loop.world, loop.body, self.data
        pos, orn = w.base_pose()
        d["t"][r] = w.t
        d["base_pos"][r] = pos
        d["base_orn"][r] = orn
        d["q"][r] = w.q
        d["qd"][r] = w.qd
        d["torque"][r] = body.tau
        d["tension"][r] = body.muscles.tension
        d["activation"][r] = body.muscles.activation
        d["V_mn"][r] = loop.V_m
        d["foot_load"][r] = loop.loads
        d["foot_contact"][r] = loop.contact
        d["stuck"][r] = w.stuck_mask
        if len(self.neurons):
            gather(loop.sim.V, self.neurons, self.V[r])
        self.rows = r + 1

    def trimmed(self) -> dict[str, np.ndarray]:
        """The body arrays cut to the rows recorded so far (views, not copies)."""
        return {k: v[: self.rows] for k, v in self.data.items()}

    def labels(self) -> dict[str, np.ndarray]:
        """Joint, muscle and foot names (the columns of the per-sample arrays)."""
        return {k: self.meta[k] for k in ("joint_names", "muscle_names", "foot_names")}


def run_closed_loop(
    network: str | Path | Any,
    mapping: str | Path | Mapping,
    duration_ms: float,
    *,
    out: str | Path | None = None,
    video: str | Path | None = None,
    record_every_ms: float = 1.0,
    progress: bool = True,
    stream: TextIO | None = None,
    fixed_base: bool = False,
    base_height: float | None = None,
    stick_at_start: bool = False,
    video_fps: float = 30.0,
    video_size: tuple[int, int] = (320, 240),
    playback_speed: float = 1.0,
    simulator: Any = None,
    stimuli: list[dict] | None = None,
    record: list[str] | None = None,
    record_every: int | None = None,
    threads: int = 1,
    video_codec: str = "auto",
    time_overlay: bool = True,
    video_parallel: bool = True,
) -> RunResult:
    """Run a network on the body of a mapping, record it, and optionally save it and a video.

    The loop stops early, as failed, when :meth:`ClosedLoop.check` finds the body flipped, the
    thorax out of its height band or a non-finite state (checked every :data:`CHECK_EVERY_S`),
    and on SIGINT/SIGTERM (KeyboardInterrupt); what was recorded up to then is kept and saved.

    Args:
        network: a network YAML or ``.snsc`` path, or a CompiledNetwork.
        mapping: a body mapping file, or a loaded :class:`sns_compiler.body.mapping.Mapping`.
        duration_ms: simulated time (ms), rounded to whole physics steps.
        out: where to save the recording (atomically; .npz or .csv by the extension,
            docs/recording.md); None saves nothing.
        video: where to write a video (.mp4 or .gif; needs ffmpeg); None for none. Frames are
            rendered headless by PyBullet's TinyRenderer with either engine (a MuJoCo run
            through a kinematic PyBullet copy of the body: :mod:`sns_compiler.body.render`).
        record_every_ms: the sampling interval (ms, rounded to physics steps) when
            ``record_every`` is not given.
        progress: print progress with an ETA and the real-time factor, then a summary line.
        stream: where progress goes (default stderr).
        fixed_base: hold the thorax fixed in space.
        base_height: start height (cm) of the base link frame; default: feet on the ground.
        stick_at_start: glue every foot to the ground where it is before the first step.
        video_fps: frames per second of the video.
        video_size: (width, height) of the video in pixels.
        playback_speed: simulated seconds per second of video.
        simulator: a pre-built simulator (with ``.net``, ``.dt``, ``.I_ext``, ``.V``,
            ``.advance``) to use instead of building one from ``network``.
        stimuli: dicts as in a network file's ``stimuli`` (canonical units: ms, nA) driving the
            network's input channels on top of the sensors; default the network file's own.
        record: exact names of the neurons whose membrane potentials (mV) are recorded;
            default the network file's ``record`` patterns, else every neuron.
        record_every: the sampling interval in neural steps, a multiple of the mapping's neural
            steps per physics step; overrides ``record_every_ms``.
        threads: kernel threads of the simulator built here.
        video_codec: ``"auto"`` (H.264 when ffmpeg has an encoder for it, else MPEG-4 part 2),
            ``"h264"`` or ``"mpeg4"``.
        time_overlay: stamp the simulated time into the video frames.
        video_parallel: draw a MuJoCo run's frames in a process of their own, on another core
            (:class:`sns_compiler.body.video.RenderProcess`; the same frames); False draws them
            between the loop's steps.

    Returns:
        The :class:`RunResult`: the body arrays (``t`` in s), the recording (``t`` in ms), times
        and the failure, if any.

    Raises:
        SNSError: an unknown ``out`` extension (before the run), a bad mapping or network, a
            simulator step that differs from the mapping's neural step, a ``record_every`` that
            is not a multiple of the steps per physics step, a ``record`` name that is not a
            neuron, a recording larger than the ``record_bytes`` limit, or a video that cannot
            be made (no ffmpeg, no H.264 encoder when ``"h264"`` is asked for, ffmpeg failing).
    """
    from ..progress import Progress
    from ..recording import body_recording, output_format

    stream = stream if stream is not None else sys.stderr
    if out is not None:
        output_format(out, "--out")
    mp = mapping if isinstance(mapping, Mapping) else load_mapping(mapping)
    if simulator is None:
        import sns_compiler as sns

        net = network if not isinstance(network, str | Path) else sns.compile_file(network)
        simulator = sns.Simulator(net, dt=mp.dt_neural, threads=threads)
    if hasattr(simulator, "set_stimuli"):
        net_stimuli = list(getattr(simulator.net, "meta", {}).get("stimuli", []))
        simulator.set_stimuli(net_stimuli if stimuli is None else stimuli)
    dt = mp.dt_physics_ms * 1e-3  # s
    n_steps = int(round(duration_ms * 1e-3 / dt))
    if record_every is not None:
        if record_every < 1 or record_every % mp.substeps:
            raise SNSError.at(
                Loc("--record-every"),
                f"--record-every {record_every} is not a multiple of the {mp.substeps} neural steps of "
                f"one physics step ({mp.dt_physics_ms:g} ms / {mp.dt_neural:g} ms)",
                f"a multiple of {mp.substeps}",
            )
        every = record_every // mp.substeps
    else:
        every = max(1, int(round(record_every_ms * 1e-3 / dt)))
    n_rec = n_steps // every + 1
    neurons = _recorded_neurons(simulator, record)
    need = n_rec * (len(neurons) + 1) * 8
    if need > fileio.limit("record_bytes"):
        raise SNSError.at(
            Loc("--record"),
            f"recording {len(neurons)} neurons for {n_rec:,} samples needs {fileio.human_bytes(need)} of "
            f"memory, more than the limit of {fileio.human_bytes(fileio.limit('record_bytes'))}",
            "fewer --record patterns, a larger --record-every, or a higher limit (SNS_MAX_RECORD_BYTES)",
        )
    writer = (VideoWriter(video, video_fps, video_size, codec=video_codec, overlay=time_overlay,
                          parallel=video_parallel)
              if video is not None else None)
    loop = ClosedLoop(mp, simulator, fixed_base=fixed_base, base_height=base_height)
    w = loop.world
    if stick_at_start:
        for f in w.foot_names:
            w.stick(f)
    recorder = BodyRecorder(loop, n_rec, neurons)
    record_row = recorder.record

    interrupted = False
    failure: str | None = None
    failed_at = math.nan
    frame_every = max(1, int(round(playback_speed / (video_fps * dt)))) if writer else 0
    check_every = max(1, min(every, int(round(CHECK_EVERY_S / dt))))
    warm_up = getattr(simulator, "compile", None)
    if warm_up is not None:
        warm_up()  # the kernel compiled before the clock starts (the first run on a machine)
    bar = Progress(n_steps * dt, "closed loop", "s simulated", stream=stream, enabled=progress)
    t0 = time.perf_counter()
    c0 = time.thread_time()
    steps = 0
    loop.sense()
    record_row()
    # nothing changes the network's arrays during the run: the kernel compares them once, not at
    # every physics step (Simulator.trust_arrays)
    trust = getattr(simulator, "trust_arrays", None)
    if trust is not None:
        trust(True)
    try:
        for k in range(1, n_steps + 1):
            loop.step()
            steps = k
            if k % check_every == 0:
                failure = loop.check()
                if failure is not None:
                    failed_at = w.t
                    record_row()
                    break
            if k % every == 0:
                record_row()
            if writer is not None and k % frame_every == 0:
                writer.frame(w)
            if progress and k % 100 == 0:
                el = time.perf_counter() - t0
                bar.update(w.t, f"real-time factor {w.t / el:.2f}" if el > 0 else "")
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        if trust is not None:
            trust(False)
    wall = time.perf_counter() - t0
    cpu = time.thread_time() - c0
    data = recorder.trimmed()
    result = RunResult(data, steps, steps * dt, wall, interrupted)
    result.failure = failure
    result.cpu_time = cpu
    result.saturations = loop.saturations
    result.info = {"n_neurons": int(len(simulator.V)), "substeps": mp.substeps}
    net_obj = getattr(simulator, "net", None)
    all_names = list(getattr(net_obj, "names", None) or [str(i) for i in range(len(simulator.V))])
    info: dict[str, Any] = {
        "dt": float(simulator.dt), "dt_physics": dt, "dt_physics_ms": float(mp.dt_physics_ms),
        "record_every": every * mp.substeps,
        "interrupted": interrupted, "failure": failure, "failed_at": failed_at,
        "foot_cap_saturations": loop.saturations, "real_time_factor": result.real_time_factor,
        "cpu_real_time_factor": result.cpu_real_time_factor,
    }
    for key in ("E_r", "R"):
        arr = getattr(net_obj, key, None)
        if isinstance(arr, np.ndarray) and arr.shape == (len(all_names),):
            info[key] = arr[neurons]
    result.recording = body_recording(data, recorder.labels(), [all_names[i] for i in neurons],
                                      recorder.V[: recorder.rows].copy(), info)
    if out is not None:
        result.recording.save(out, "--out")
        result.out = Path(out)
    if writer is not None:
        writer.close()
        result.video = Path(video)
    if progress:
        if failure is not None:
            state = f"FAILED at t = {failed_at:.4f} s ({failure}) after"
        elif interrupted:
            state = "interrupted after"
        else:
            state = "done:"
        print(
            f"{state} {steps} physics steps, {result.sim_time:.3f} s simulated in "
            f"{wall:.2f} s wall ({cpu:.2f} s CPU); real-time factor {result.real_time_factor:.2f} wall, "
            f"{result.cpu_real_time_factor:.2f} CPU; foot-force-cap saturations: {loop.saturations}",
            file=stream,
            flush=True,
        )
    w.close()
    return result


def _recorded_neurons(simulator: Any, record: list[str] | None) -> np.ndarray:
    """Indices of the neurons to record: exact ``record`` names, else the network file's
    ``record`` patterns, else every neuron."""
    net = getattr(simulator, "net", None)
    names = list(getattr(net, "names", None) or [])
    n = len(simulator.V)
    if record is None:
        patterns = list(getattr(net, "meta", {}).get("record") or [])
        if not patterns or not names:
            return np.arange(n, dtype=np.int64)
        from ..names import select

        return np.asarray(select(names, patterns, "record", "neuron", label="record pattern"), dtype=np.int64)
    pos = {nm: i for i, nm in enumerate(names)}
    missing = [r for r in record if r not in pos]
    if missing:
        from ..errors import did_you_mean

        raise SNSError.at(Loc("--record"), f"'{missing[0]}' is not a neuron of the network"
                          + did_you_mean(missing[0], names[:5000]), "a neuron name")
    return np.asarray([pos[r] for r in record], dtype=np.int64)


def _video_size(text: str | None) -> tuple[int, int]:
    import re

    if text is None:
        return (320, 240)
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m or not (16 <= int(m.group(1)) <= 4096 and 16 <= int(m.group(2)) <= 4096):
        raise SNSError.at(Loc("--video-size"), f"--video-size {text!r} is not WIDTHxHEIGHT",
                          "e.g. 640x480 (16 to 4096 pixels each)")
    w, h = int(m.group(1)), int(m.group(2))
    return (w + w % 2, h + h % 2)  # yuv420p needs even sizes


def run_closed_loop_cli(args: Any, duration_ms: float | None, dt_ms: float | None) -> int:
    """``sns run NETWORK --body MAPPING [--duration 5s] [--out run.npz] [--video run.mp4]``.

    ``args`` is the CLI namespace (network, body, out, video, param, stim; optional: record,
    record_every, threads, video_size, video_fps, video_codec, no_time_overlay). ``duration_ms``
    None takes the network file's ``simulation.duration``. Returns the exit code: 0, 130 when
    interrupted, :data:`EXIT_FAILED` (3) when the run was stopped as failed (the body flipped,
    the thorax left the mapping's ``stop.height`` band, or a state became non-finite); the
    recording up to the stop is saved in every case.
    """
    import sns_compiler as sns

    from ..cliargs import parse_params
    from ..names import split_patterns
    from ..resources import resolve_body

    mp = load_mapping(resolve_body(args.body, "--body"))
    if dt_ms is not None and abs(dt_ms - mp.dt_neural) > 1e-9 * mp.dt_neural:
        raise SNSError.at(Loc("--dt"), f"--dt {dt_ms:g} ms differs from the mapping's neural "
                          f"step {mp.dt_neural:g} ms", "no --dt, or the mapping's neural step")
    fps = getattr(args, "video_fps", None)
    if fps is not None and not (0 < fps <= 240 and math.isfinite(fps)):
        raise SNSError.at(Loc("--video-fps"), f"--video-fps {fps:g} is out of range", "1 to 240 frames per s")
    size = _video_size(getattr(args, "video_size", None))
    params = parse_params(args.param) if getattr(args, "param", None) else None
    net = sns.compile_file(args.network, params)
    if duration_ms is None:
        duration_ms = net.meta.get("duration")
        if duration_ms is None:
            raise SNSError.at(Loc("--duration"), f"{args.network} sets no simulation.duration",
                              "--duration, e.g. 5s or 200ms")
    if round(duration_ms / mp.dt_physics_ms) < 1:
        raise SNSError.at(Loc("--duration"), f"the run ({duration_ms:g} ms) is shorter than one physics step "
                          f"({mp.dt_physics_ms:g} ms)", "a duration of at least one physics step")
    record = None
    patterns = split_patterns(getattr(args, "record", None))
    if patterns:
        from ..names import select

        record = [net.names[i] for i in select(net.names, patterns, "--record", "neuron",
                                               label="record pattern")]
    from ..stimuli import parse_cli_stimulus

    stimuli = list(net.meta.get("stimuli", []))
    for text in getattr(args, "stim", None) or []:
        stimuli.append(parse_cli_stimulus(text, net.input_names, list(net.ch_scale)))
    res = run_closed_loop(net, mp, duration_ms, out=args.out, video=getattr(args, "video", None),
                          progress=True, stimuli=stimuli, record=record,
                          record_every=getattr(args, "record_every", None),
                          threads=getattr(args, "threads", 1) or 1,
                          video_fps=fps or 30.0, video_size=size,
                          video_codec=getattr(args, "video_codec", None) or "auto",
                          time_overlay=not getattr(args, "no_time_overlay", False))
    state = " (interrupted: partial recording saved)" if res.interrupted else ""
    if res.failure is not None:
        state = f" (FAILED: {res.failure}; recording up to there saved)"
    rec = res.recording
    print(f"wrote {args.out}: {len(rec.t)} samples of body state and {len(rec.names)} neuron traces, "
          f"{res.sim_time:.3f} s simulated in {res.wall_time:.3f} s "
          f"(real-time factor {res.real_time_factor:.3f}){state}"
          + (f"; video {res.video}" if res.video else ""))
    if res.failure is not None:
        return EXIT_FAILED
    return 130 if res.interrupted else 0
