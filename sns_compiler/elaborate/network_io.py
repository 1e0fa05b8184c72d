"""The network's inputs, stimuli, recording patterns and simulation settings (root file only)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import fileio
from ..errors import ErrorCollector, SNSError, did_you_mean
from ..expr import ExprError, evaluate
from ..graph import InputChannel, name_matcher
from ..loader import Loader, Source
from ..stimuli import (
    AMOUNT_EXPECTED,
    KEY_DIMS,
    REQUIRED_KEYS,
    SLOPE_EXPECTED,
    load_csv,
    stimulus_problem,
    to_current,
)
from ..units import UnitError, parse_quantity
from .results import Frame, NeuronTable, Raw

STIM_DIMS = KEY_DIMS


class NetworkIO:
    """Inputs, stimuli, record and simulation of the root file (a part of the Elaborator)."""

    root: Source
    loader: Loader
    errors: ErrorCollector
    table: NeuronTable

    def inputs(self, top: Frame) -> dict[str, InputChannel]:
        """Input channels: target indices and scale (nA per unit value)."""
        src = self.root
        inputs: dict[str, InputChannel] = {}
        for name, spec in src.model.inputs.items():
            path = ("inputs", name)
            idx_list = []
            for j, t in enumerate(spec.targets):
                idx = self.resolve_ref(top, t, Raw(t, src, path + ("targets", j)), "in")  # type: ignore[attr-defined]
                if idx is not None:
                    idx_list.append(idx)
            scale = self.input_scale(name)
            if idx_list and scale is not None:
                inputs[name] = InputChannel(name, np.unique(np.concatenate(idx_list)), scale)
        return inputs

    def input_scale(self, name: str) -> float | None:
        """The scale of input channel ``name`` (nA), evaluated with the root file's parameters."""
        src = self.root
        spec = src.model.inputs[name]
        return self.quantity(  # type: ignore[attr-defined]
            Raw(spec.scale, src, ("inputs", name, "scale")),
            "current",
            self.file_env(src),
            (),
            "scale",  # type: ignore[attr-defined]
        )

    def record_patterns(self) -> list[str]:
        """The record globs, each checked to match a neuron."""
        src = self.root
        record = list(src.model.record)
        names = self.table.names
        for j, pat in enumerate(record):
            if not any(map(name_matcher(pat), names)):
                self.errors.add(
                    src.loc(("record", j)),
                    f"record pattern '{pat}' matches no neuron" + did_you_mean(pat, names[:2000]),
                    "a glob over neuron names, e.g. 'hc.*'",
                )
        return record

    def simulation(self) -> tuple[float | None, float | None]:
        """(dt, duration) in ms from the file's ``simulation`` section (None where absent)."""
        src = self.root
        dt = duration = None
        if src.model.simulation is not None:
            sim = src.model.simulation
            dt = self.quantity(Raw(sim.dt, src, ("simulation", "dt")), "time", {}, (), "dt")  # type: ignore[attr-defined]
            if dt is not None and dt <= 0:
                self.errors.add(src.loc(("simulation", "dt")), "'dt' must be > 0", "a positive time")
            if sim.duration is not None:
                duration = self.quantity(  # type: ignore[attr-defined]
                    Raw(sim.duration, src, ("simulation", "duration")), "time", {}, (), "duration"
                )
        return dt, duration

    def stimuli(self, inputs: dict[str, InputChannel]) -> list[dict[str, Any]]:
        """The root file's stimuli as plain rows, each checked against its kind.

        Times (start, stop, width, period) are in ms, frequency in 1/ms, phase in rad; value, amplitude
        and offset in nA (a plain number is multiplied by the channel's scale), slope in nA/ms. A
        ``csv`` row also carries the resolved file path, its column and the file position. Each
        problem (an unknown input, a missing key, an unreadable CSV file, a bad value) is added to
        the error collector and the stimulus is left out.

        Args:
            inputs: the channels built by ``inputs``; a stimulus on a declared channel that failed
                to build is skipped silently (its error is already reported).

        Returns:
            One dict per valid stimulus, in file order, with ``input`` and ``kind`` keys.
        """
        src = self.root
        out = []
        for j, st in enumerate(src.model.stimuli):
            path = ("stimuli", j)
            if st.input not in inputs:
                if st.input not in src.model.inputs:
                    self.errors.add(
                        src.loc(path + ("input",)),
                        f"unknown input '{st.input}'{did_you_mean(st.input, src.model.inputs)}",
                        "an input channel declared under 'inputs'",
                    )
                continue
            row: dict[str, Any] = {"input": st.input, "kind": st.kind}
            for key in ("start", "stop", "width", "period", "frequency", "phase"):
                v = getattr(st, key)
                if v is not None:
                    row[key] = self.quantity(Raw(v, src, path + (key,)), STIM_DIMS[key], {}, (), key)
            for key in ("value", "amplitude", "offset"):
                v = getattr(st, key)
                if v is not None:
                    row[key] = self._stim_amount(Raw(v, src, path + (key,)), inputs[st.input].scale, key)
            if st.slope is not None:
                row["slope"] = self._stim_amount(
                    Raw(st.slope, src, path + ("slope",)), inputs[st.input].scale, "slope"
                )
            if st.kind == "csv":
                if not st.file:
                    self.errors.add(src.loc(path), "a csv stimulus needs 'file'", "file: path/to/data.csv")
                    continue
                row["column"] = st.column
                row["loc"] = str(src.loc(path + ("file",)))
                try:
                    row["file"] = str(
                        fileio.resolve_input(
                            src.path.parent,
                            st.file,
                            src.loc(path + ("file",)),
                            self.loader.roots,
                            "cannot read stimulus file",
                            "a CSV file with a header row, relative to this file",
                        )
                    )
                    load_csv(row)
                except SNSError as exc:
                    d = exc.diagnostics[0]
                    where = d.loc if d.loc is not None and d.loc.line > 0 else src.loc(path + ("file",))
                    self.errors.add(where, d.message, d.expected)
                    continue
            needed = tuple(k for k in REQUIRED_KEYS[st.kind] if k != "file")  # csv: checked above
            missing = [k for k in needed if k not in row]
            if missing:
                self.errors.add(
                    src.loc(path),
                    f"a {st.kind} stimulus needs {', '.join(missing)}",
                    f"keys {', '.join(needed)}",
                )
                continue
            if any(v is None for v in row.values() if not isinstance(v, str)):
                continue
            problem = stimulus_problem(row)
            if problem:
                self.errors.add(src.loc(path + (problem[0],)), problem[1], problem[2])
                continue
            if st.kind == "sine" and "frequency" not in row and "period" not in row:
                self.errors.add(
                    src.loc(path),
                    "a sine stimulus needs 'frequency' or 'period'",
                    "frequency: '2 Hz' or period: '500 ms'",
                )
                continue
            out.append(row)
        return out

    def _stim_amount(self, raw: Raw, scale: float, key: str) -> float | None:
        """A stimulus value, amplitude, offset or slope in nA (or nA/ms); see stimuli.to_current."""
        expected = SLOPE_EXPECTED if key == "slope" else AMOUNT_EXPECTED
        v = raw.value
        try:
            q = (
                parse_quantity(v)
                if isinstance(v, int | float) and not isinstance(v, bool)
                else evaluate(str(v), {})
            )
        except (ExprError, UnitError) as exc:
            self.errors.add(raw.src.marks.text_loc(raw.path, getattr(exc, "offset", 0)), str(exc), expected)
            return None
        try:
            return to_current(q, key, scale)
        except UnitError as exc:
            self.errors.add(raw.loc, str(exc), expected)
            return None
