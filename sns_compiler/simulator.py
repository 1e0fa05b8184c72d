"""The simulator: owns the state of one compiled network and steps it with the numba kernel.

``run()`` simulates a duration in chunks (stimuli evaluated per chunk, recording into
preallocated arrays, progress reported, partial results kept on interruption); ``step()`` and
``advance()`` are the entry points for closed loop with a physics body.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from . import fileio
from .compiler import CompiledNetwork
from .errors import SNSError, did_you_mean
from .gates import h_inf, m_inf
from .graph import name_matcher
from .kernel import (
    StepInputs,
    call_kernel,
    compiled_net_arrays,
    make_box,
    parallel_run_steps,
    run_boxed,
    run_steps,
    state_arrays,
)
from .recording import Recording
from .stimuli import channel_currents

_EMPTY_F2 = np.zeros((0, 0))
#: steps of stimulus currents evaluated at once by Simulator.advance
STIMULUS_BLOCK = 2000
_EMPTY_I = np.zeros(0, dtype=np.int64)


class Simulator:
    """State and stepping of one network. Units: ms, mV, nA."""

    def __init__(self, net: CompiledNetwork, dt: float | None = None, threads: int = 1):
        """``threads`` > 1 uses the opt-in parallel kernel (OpenMP); serial is the default."""
        self.net = net
        self.threads = int(threads)
        if self.threads < 1:
            raise SNSError.at(None, f"threads = {threads} is not a positive number", "threads ≥ 1")
        self._kernel = run_steps
        if self.threads > 1:
            import numba

            self._kernel = parallel_run_steps()
            numba.set_num_threads(min(self.threads, numba.config.NUMBA_NUM_THREADS))
        self.dt = float(dt if dt is not None else (net.dt or 0.1))
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise SNSError.at(None, f"time step {dt} ms is not positive", "dt > 0")
        n = net.n_neurons
        self.I_ext = np.zeros(n)
        self._V = np.zeros(n)
        self._V_view: np.ndarray | None = None  # the read-only view that V returns
        self.h = np.zeros(net.nap_idx.shape[0])
        self.m = np.zeros(net.nap_idx.shape[0])
        #: activation classes per block of the long rows' column-blocked layout (None: as
        #: :func:`~sns_compiler.kernel.class_blocks` chooses); taken by :meth:`reload_arrays`
        self.block_classes: int | None = None
        self._net_arrays = compiled_net_arrays(net)
        self._state = state_arrays(self._V, self.h, self.m, self.I_ext, net.cls_pre.shape[0])
        self._entries: dict[tuple, Any] = {}
        self._no_ch_ptr = np.zeros(1, dtype=np.int64)
        self._no_rec = np.zeros((0, 0))
        self._stimuli: list[dict[str, Any]] = []
        self._ch_dirty = False  # channel currents left in the kernel's scratch by the last call
        self._box: Any = None  # the bundles as one argument (kernel.KernelBox), made at the first call
        self.reset()

    def reload_arrays(self) -> None:
        """Take the network's arrays again (its values are read at every step, except the copied
        weights of rows with more than ``kernel.SEGMENT_ROW`` synapses, and the row layout):
        call it after changing ``net.syn_w`` of such a network, or its structure, in place (or
        ``block_classes``)."""
        self._net_arrays = compiled_net_arrays(self.net, self.block_classes)
        self._entries.clear()  # the arrays' types may have changed with them
        self._box = None  # it holds the replaced bundle

    def trust_arrays(self, on: bool = True) -> None:
        """Promise (``on``) that the network's parameter arrays (``net.nrn``, ``cls_par``,
        ``syn_w``, ``nap_par``) are not changed in place until ``trust_arrays(False)``: the
        kernel then compares them with its copy once more, at the next call, instead of at every
        call (≈ 2.5 µs a call on a 1,100-neuron network; what a closed loop of 5 steps a call
        notices). :func:`sns_compiler.body.closed_loop.run_closed_loop` makes the promise for the
        length of its run. Changing an array in place while it holds gives stale results."""
        self._state.cache_dt[1] = 1.0 if on else 0.0

    @property
    def V(self) -> np.ndarray:
        """Membrane potentials (mV), read-only view (one view, made once: the closed loop reads
        it several times a physics step)."""
        v = self._V_view
        if v is None:
            v = self._V_view = self._V.view()
            v.flags.writeable = False
        return v

    def reset(self) -> None:
        """Back to t = 0: V = V0; the NaP gates at the file's m0, h0 where given, else at their
        steady state at V0 (m∞(V0), h∞(V0)); external currents zero."""
        net = self.net
        self.t = 0.0
        self.steps = 0
        self._V[:] = net.V0
        self.I_ext[:] = 0.0
        if self._ch_dirty:
            self._drop_channel_currents()
        if len(self.h):
            p = net.nap_par
            V0 = net.V0[net.nap_idx]
            self.h[:] = h_inf(p, V0)
            self.m[:] = m_inf(p, V0)
            given_gates = ((getattr(net, "nap_h0", None), self.h), (getattr(net, "nap_m0", None), self.m))
            for given, gate in given_gates:
                if given is not None:
                    set_ = ~np.isnan(given)
                    gate[set_] = given[set_]

    def set_state(
        self, V: np.ndarray | None = None, h: np.ndarray | None = None, m: np.ndarray | None = None
    ) -> None:
        """Overwrite the state: membrane potentials ``V`` (mV, one per neuron) and the NaP gates
        ``h`` and ``m`` (one per NaP neuron, in ``net.nap_idx`` order); ``None`` keeps a part."""
        if V is not None:
            self._V[:] = V
        if h is not None:
            self.h[:] = h
        if m is not None:
            self.m[:] = m

    def _call(
        self,
        n_steps: int,
        ch_vals: np.ndarray,
        ch_ptr: np.ndarray,
        ch_idx: np.ndarray,
        rec_idx: np.ndarray,
        rec_every: int,
        rec_out: np.ndarray,
        phase: int,
        key: Any = None,
    ) -> int:
        """``n_steps`` kernel steps (the serial kernel through the boxed bundles); ``key``: the
        caller's name for these argument types, when it knows they never vary (else found from
        the arrays' dimensions and layout)."""
        if ch_ptr.shape[0] > 1:
            self._ch_dirty = True
        elif self._ch_dirty:
            self._drop_channel_currents()
        inputs = StepInputs(ch_vals, ch_ptr, ch_idx, rec_idx, rec_out)
        # the compiled entry point of these argument types, found once (kernel.call_kernel)
        if key is None:
            key = (ch_vals.ndim, rec_out.ndim, ch_vals.flags.c_contiguous, rec_out.flags.c_contiguous)
        if self._kernel is run_steps:
            return call_kernel(run_boxed, (n_steps, self.dt, self._boxed(), inputs, rec_every, phase),
                               self._entries, key)
        args = (n_steps, self.dt, self._net_arrays, self._state, inputs, rec_every, phase)
        return call_kernel(self._kernel, args, self._entries, key)

    def _drop_channel_currents(self) -> None:
        """Zero the input channels' currents the kernel keeps in its scratch (``work[1]``): a
        call with channels leaves them there, and a later call without channels would add them
        again at every step (a command stuck on). The event-driven steps then recompute every
        neuron at their next step, as after any change they cannot see."""
        st = self._state
        st.work[1][:] = 0.0
        n = self._V.shape[0]
        if st.iwork.shape[0] >= 5 * n + 10:
            st.iwork[5 * n + 5] = 0  # the bundle last used: none, so the next call starts afresh
        self._ch_dirty = False

    def _boxed(self) -> Any:
        """The network's arrays and the state as one kernel argument (kernel.KernelBox: unboxed as one
        pointer instead of ~40 arrays, ≈1.5 µs a call), made once, again after reload_arrays."""
        box = self._box
        if box is None:
            box = self._box = make_box(self._net_arrays, self._state)
        return box

    def set_stimuli(self, stimuli: list[dict[str, Any]] | None) -> None:
        """Stimuli that :meth:`advance` applies on top of ``I_ext`` (closed loop with a body).

        Each is a stimulus dict as in the network file's ``stimuli`` (canonical units), on one of
        the network's input channels; they are evaluated at the simulator's own time.
        """
        stimuli = list(stimuli or [])
        for st in stimuli:
            self.net.input_index(st["input"])  # SNSError naming the channel if unknown
        self._stimuli = stimuli
        self._stim_cache: dict[str, Any] = {}
        self._stim_block: tuple[int, np.ndarray | None] = (0, None)

    def advance(self, n_steps: int = 1) -> None:
        """``n_steps`` neural steps with the current ``I_ext`` (closed-loop entry point), plus the
        stimuli given to :meth:`set_stimuli`, if any."""
        if self._stimuli:
            net = self.net
            # stimuli are evaluated for a block of steps at once (numpy per stimulus costs
            # ~10 µs a call, more than the network's step) and sliced: the same times, so the
            # same currents, as evaluating each call's steps
            b0, block = self._stim_block
            if block is None or self.steps < b0 or self.steps + n_steps > b0 + block.shape[0]:
                b0 = self.steps
                t = (b0 + np.arange(max(n_steps, STIMULUS_BLOCK))) * self.dt
                block = channel_currents(self._stimuli, net.input_names, t, self._stim_cache)
                block = np.ascontiguousarray(block)
                self._stim_block = (b0, block)
            k = self.steps - b0
            ch = block[k : k + n_steps]
            # (rows of a C-contiguous block: always the same argument types)
            self._call(n_steps, ch, net.ch_ptr, net.ch_idx, _EMPTY_I, 1, self._no_rec, 0, key="stimuli")
        else:
            self._call(n_steps, _EMPTY_F2, self._no_ch_ptr, _EMPTY_I, _EMPTY_I, 1, self._no_rec, 0,
                       key="no inputs")
        self.steps += n_steps
        self.t = self.steps * self.dt

    def compile(self) -> None:
        """Compile the kernel entry point that :meth:`advance` uses (or load it from numba's
        cache: ≈20 s the first time on a machine, then under a second), making no step. A closed
        loop calls it before its clock starts, so that its real-time factor is the loop's."""
        self.advance(0)

    def step(self, inputs: dict[str, float] | None = None) -> np.ndarray:
        """One step; ``inputs`` are input-channel values (× the channel scale) for this step."""
        if inputs:
            net = self.net
            vals = np.zeros((1, len(net.input_names)))
            for name, v in inputs.items():
                c = net.input_index(name)
                vals[0, c] = v * net.ch_scale[c]
            self._call(1, vals, net.ch_ptr, net.ch_idx, _EMPTY_I, 1, self._no_rec, 0)
            self.steps += 1
            self.t = self.steps * self.dt
        else:
            self.advance(1)
        return self.V

    def record_indices(self, patterns: list[str] | None) -> np.ndarray:
        """Indices (network order, each once) of the neurons matched by ``patterns`` (the name
        syntax of :mod:`sns_compiler.names`); every neuron when ``patterns`` is empty or None.

        Raises:
            SNSError: a pattern that matches no neuron (with the closest names).
        """
        names = self.net.names
        if not patterns:
            return np.arange(len(names), dtype=np.int64)
        idx: list[int] = []
        seen: set[int] = set()
        for pat in patterns:
            match = name_matcher(pat)
            hits = [i for i, n in enumerate(names) if match(n)]
            if not hits:
                raise SNSError.at(
                    None,
                    f"record pattern '{pat}' matches no neuron" + did_you_mean(pat, names[:5000]),
                    "a glob over neuron names, e.g. 'hc.*'",
                )
            for i in hits:
                if i not in seen:
                    seen.add(i)
                    idx.append(i)
        return np.asarray(idx, dtype=np.int64)

    def run(
        self,
        duration: float,
        record: list[str] | None = None,
        stimuli: list[dict[str, Any]] | None = None,
        record_every: int = 1,
        chunk_steps: int = 20000,
        progress: Callable[[float, float], None] | None = None,
    ) -> Recording:
        """Simulate ``duration`` ms from the current state; returns the recording.

        Stimuli default to those of the network file. On KeyboardInterrupt the recording made so
        far is returned with ``complete=False``.
        """
        net = self.net
        if not math.isfinite(duration) or duration < 0:
            raise SNSError.at(None, f"duration {duration} ms is not valid", "a positive duration")
        steps_f = duration / self.dt
        if not steps_f <= fileio.limit("steps"):
            raise fileio.limit_error(
                None, "steps", f"a run of {duration:g} ms at dt = {self.dt:g} ms ({steps_f:.3g} steps)"
            )
        n_steps = int(round(steps_f))
        rec_idx = self.record_indices(record if record is not None else net.meta.get("record") or None)
        rec_every = max(1, min(int(record_every), n_steps + 1))  # the kernel takes an int64
        n_rows = n_steps // rec_every
        need = (n_rows + 1) * (len(rec_idx) + 1) * 8
        if need > fileio.limit("record_bytes"):
            raise SNSError.at(
                None,
                f"recording {len(rec_idx)} neurons for {n_rows + 1:,} samples needs "
                f"{fileio.human_bytes(need)} of memory, more than the limit of "
                f"{fileio.human_bytes(fileio.limit('record_bytes'))}",
                "a shorter duration, fewer --record patterns, a larger --record-every, or a higher "
                "limit (environment variable SNS_MAX_RECORD_BYTES)",
            )
        start_problem = self.check_finite()
        if start_problem:
            return Recording(
                np.zeros(0),
                [net.names[i] for i in rec_idx],
                np.zeros((0, len(rec_idx))),
                {},
                False,
                start_problem + " (before the run)",
            )
        out = np.empty((n_rows + 1, len(rec_idx)))
        out[0] = self._V[rec_idx]
        t = np.empty(n_rows + 1)
        t[0] = self.t
        stims = list(net.meta.get("stimuli", [])) if stimuli is None else stimuli
        channels = net.input_names
        cache: dict[str, Any] = {}
        rows = 1
        done = 0
        phase = 0
        complete = True
        nonfinite = ""
        try:
            while done < n_steps:
                k = min(chunk_steps, n_steps - done)
                t_steps = (self.steps + np.arange(k)) * self.dt
                ch = (
                    channel_currents(stims, channels, t_steps, cache)
                    if (stims and channels)
                    else np.zeros((k, len(channels)))
                )
                V0, h0, m0 = self._V.copy(), self.h.copy(), self.m.copy()
                steps0, phase0, rows0 = self.steps, phase, rows
                got = self._call(k, ch, net.ch_ptr, net.ch_idx, rec_idx, rec_every, out[rows:], phase)
                phase = (phase + k) % rec_every
                rows += got
                done += k
                self.steps += k
                self.t = self.steps * self.dt
                if not self._finite():
                    # replay the chunk one step at a time to find the first non-finite step
                    self._V[:], self.h[:], self.m[:] = V0, h0, m0
                    self.steps, phase, rows = steps0, phase0, rows0
                    done -= k
                    for j in range(k):
                        got = self._call(
                            1, ch[j : j + 1], net.ch_ptr, net.ch_idx, rec_idx, rec_every, out[rows:], phase
                        )
                        phase = (phase + 1) % rec_every
                        self.steps += 1
                        self.t = self.steps * self.dt
                        done += 1
                        bad = np.flatnonzero(~np.isfinite(self._V))
                        bad_h = np.flatnonzero(~np.isfinite(self.h))
                        if len(bad) or len(bad_h):
                            i = int(bad[0]) if len(bad) else int(net.nap_idx[bad_h[0]])
                            what = "membrane potential" if len(bad) else "sodium inactivation h"
                            value = self._V[i] if len(bad) else self.h[bad_h[0]]
                            nonfinite = (
                                f"the {what} of neuron '{net.names[i]}' became {value} at "
                                f"t = {self.t:g} ms (step {self.steps}); the recording stops before it"
                            )
                            break
                        rows += got
                    complete = False
                    break
                if progress is not None:
                    progress(done * self.dt, n_steps * self.dt)
        except KeyboardInterrupt:
            complete = False
        # times of recorded rows: row r (r ≥ 1) is after r·rec_every steps from the start
        t0 = t[0]
        t[1:rows] = t0 + np.arange(1, rows) * rec_every * self.dt
        return Recording(
            t[:rows].copy(),
            [net.names[i] for i in rec_idx],
            out[:rows].copy(),
            {"E_r": net.E_r[rec_idx].copy(), "R": net.R[rec_idx].copy(), "dt": np.array(self.dt),
             "record_every": np.array(rec_every)},
            complete,
            nonfinite,
        )

    def _finite(self) -> bool:
        return bool(np.isfinite(self._V).all() and np.isfinite(self.h).all() and np.isfinite(self.m).all())

    def check_finite(self) -> str:
        """'' if the state is finite, else a message naming the first non-finite neuron and the
        time (for closed-loop callers of :meth:`advance`, which do not check by themselves)."""
        if self._finite():
            return ""
        bad = np.flatnonzero(~np.isfinite(self._V))
        gates = ~(np.isfinite(self.h) & np.isfinite(self.m))
        i = int(bad[0]) if len(bad) else int(self.net.nap_idx[np.flatnonzero(gates)[0]])
        return f"the state of neuron '{self.net.names[i]}' is not finite at t = {self.t:g} ms"
