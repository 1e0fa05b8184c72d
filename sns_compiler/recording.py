"""The one recording format of open- and closed-loop runs (docs/recording.md).

A :class:`Recording` holds membrane potentials of the recorded neurons and, for a closed-loop
run, the body state at the same sample times. It is written as ``.npz`` (the complete record,
read back by :meth:`Recording.load` and ``sns plot``) or ``.csv`` (one row per sample, for
spreadsheets and other tools); the format follows the file's extension.

Format version 2 (this module). Time is in **ms** everywhere in the file (the project's internal
unit). Every array has its unit in the ``units`` member (a JSON object, array name → unit):

| array | unit | shape / meaning |
|---|---|---|
| `t` | ms | (n,) sample times |
| `names` | text | (N,) recorded neurons |
| `V` | mV | (n, N) membrane potentials |
| `E_r`, `R` | mV | (N,) resting potential and range per neuron |
| `complete` | bool | the run reached its end |
| `nonfinite` | text | why it stopped on a NaN/inf state (if it did) |
| `dt` | ms | neural time step |
| `record_every` | steps | neural steps between samples |
| *closed loop only:* | | |
| `base_pos` | cm | (n, 3) thorax position |
| `base_orn` | 1 | (n, 4) orientation quaternion (x, y, z, w) |
| `q`, `qd` | rad, rad/s | (n, joints) joint angles and speeds |
| `torque` | dyn·cm | (n, joints) commanded torques |
| `tension`, `activation` | dyn | (n, muscles) muscle tension and activation |
| `V_mn` | mV | (n, muscles) motor-neuron voltage per muscle |
| `foot_load` | dyn | (n, feet) load on each foot |
| `foot_contact` | dyn | (n, feet) ground contact force |
| `stuck` | bool | (n, feet) foot held by a stance constraint |
| `joint_names`, `muscle_names`, `foot_names` | text | labels of the columns above |
| `dt_physics` | ms | physics step |
| `interrupted` | bool | stopped by SIGINT/SIGTERM |
| `failure`, `failed_at` | text, ms | why and when a run was stopped as failed |
| `foot_cap_saturations` | count | foot-steps at the stick constraint's force cap |
| `real_time_factor`, `cpu_real_time_factor` | 1 | simulated over wall (and over CPU) time |

The unit strings are those of the ``units`` member: ``dyn*cm`` for torque, ``1`` for a
dimensionless value, ``text``, ``bool``, ``count`` and ``steps`` for the others.

Older files (format 1, written before this module: no ``format_version``) are read: an open-loop
one as it is (its ``t`` was already in ms), a closed-loop one converted (its ``t``,
``dt_physics`` and ``failed_at_s`` were in s). A file of a newer format version is refused with a
message naming both versions.
"""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import fileio
from .errors import Loc, SNSError, did_you_mean

FORMAT = "sns-recording"
"""The ``format`` member of every recording file (and the first word of a CSV's first line)."""
FORMAT_VERSION = 2
"""The format version this module writes; :meth:`Recording.load` reads versions 1 and 2."""
FORMATS = ("npz", "csv")
"""The recording formats, chosen by the output file's extension."""

UNITS: dict[str, str] = {
    "t": "ms", "names": "text", "V": "mV", "E_r": "mV", "R": "mV", "complete": "bool",
    "nonfinite": "text", "dt": "ms", "record_every": "steps",
    "base_pos": "cm", "base_orn": "1", "q": "rad", "qd": "rad/s", "torque": "dyn*cm",
    "tension": "dyn", "activation": "dyn", "V_mn": "mV", "foot_load": "dyn", "foot_contact": "dyn",
    "stuck": "bool", "joint_names": "text", "muscle_names": "text", "foot_names": "text",
    "dt_physics": "ms", "interrupted": "bool", "failure": "text", "failed_at": "ms",
    "foot_cap_saturations": "count", "real_time_factor": "1", "cpu_real_time_factor": "1",
}
"""The unit of every array a recording may hold (``"1"``: dimensionless; ``"text"``, ``"bool"``,
``"count"``, ``"steps"``); an array not listed is written with unit ``"1"``."""
BODY_SERIES: dict[str, str | tuple[str, ...]] = {
    "base_pos": ("x", "y", "z"), "base_orn": ("qx", "qy", "qz", "qw"), "q": "joint_names",
    "qd": "joint_names", "torque": "joint_names", "tension": "muscle_names",
    "activation": "muscle_names", "V_mn": "muscle_names", "foot_load": "foot_names",
    "foot_contact": "foot_names", "stuck": "foot_names",
}
"""The per-sample body arrays of a closed-loop recording -> the labels of their columns: the
name of the label array (``joint_names``, ...) or the labels themselves (``x``, ``y``, ``z``)."""
_CORE = ("t", "names", "V", "complete", "nonfinite")
_EXPECTED = "a .npz written by 'sns run'"


def output_format(path: str | Path, flag: str = "--out") -> str:
    """The recording format an output path asks for, from its extension (case ignored); called
    before a run starts so that a wrong name costs nothing.

    Args:
        path: the output file.
        flag: the command-line flag that named it, for the message.

    Returns:
        ``"npz"`` or ``"csv"``.

    Raises:
        SNSError: any other extension, or none.
    """
    suffix = Path(str(path)).suffix.lower()
    fmt = suffix.lstrip(".")
    if fmt not in FORMATS:
        raise SNSError.at(
            Loc(flag),
            f"{flag} {str(path)!r}: unknown recording format '{suffix or '(none)'}'",
            "a .npz file (complete, read by 'sns plot') or a .csv file (a table of samples)",
        )
    return fmt


@dataclass
class Recording:
    """Recorded membrane potentials ``V`` (mV) at times ``t`` (ms), one column per neuron name;
    for a closed-loop run also the body state (``meta``: see :data:`UNITS`) at the same times.

    ``rec["name"]`` is one neuron's trace (mV); a name that was not recorded is a KeyError
    with a suggestion.

    Attributes:
        t: (n,) sample times (ms).
        names: the N recorded neurons, in column order.
        V: (n, N) membrane potentials (mV).
        meta: the other arrays of the file by member name (the module's table gives their
            units): ``dt``, ``record_every``, ``E_r`` and ``R`` per neuron when known, and for a
            closed-loop run the body state and run information.
        complete: whether the run reached its end.
        nonfinite: why the run stopped early on a NaN or infinite state, or ``""``.
    """

    t: np.ndarray
    names: list[str]
    V: np.ndarray  # (len(t), len(names))
    meta: dict[str, Any] = field(default_factory=dict)
    complete: bool = True
    nonfinite: str = ""  # why the run stopped early on a NaN or infinite state, if it did

    # -- access -----------------------------------------------------------------------------
    def __getitem__(self, name: str) -> np.ndarray:
        """The trace (mV) of one recorded neuron; KeyError with a suggestion otherwise."""
        try:
            return self.V[:, self.names.index(name)]
        except ValueError:
            raise KeyError(f"'{name}' was not recorded{did_you_mean(name, self.names)}") from None

    def U(self, name: str, E_r: float) -> np.ndarray:
        """The trace of one neuron as its voltage above rest, U = V − E_r.

        Args:
            name: a recorded neuron.
            E_r: its resting potential (mV).

        Returns:
            U (mV) at every sample.

        Raises:
            KeyError: ``name`` was not recorded.
        """
        return self[name] - E_r

    def select(self, pattern: str) -> dict[str, np.ndarray]:
        """The traces of the recorded neurons a name pattern matches.

        Args:
            pattern: one pattern of :mod:`sns_compiler.names` (``*`` and ``?`` wildcards,
                ``layer[3]``, ``layer[1:3]``, ``layer``).

        Returns:
            Neuron name -> trace (mV), in recording order; empty when nothing matches.

        Raises:
            SNSError: a malformed pattern.
        """
        from .names import NameMatcher

        match = NameMatcher(pattern)
        return {n: self.V[:, i] for i, n in enumerate(self.names) if match(n)}

    @property
    def has_body(self) -> bool:
        """Whether the recording holds a body's state (a closed-loop run)."""
        return "q" in self.meta

    def labels(self, key: str) -> list[str]:
        """Column labels of a per-sample body array: joint, muscle or foot names, or ``x``,
        ``y``, ``z`` (``base_pos``) and ``qx`` ... ``qw`` (``base_orn``).

        Raises:
            KeyError: ``key`` is not one of :data:`BODY_SERIES`.
        """
        spec = BODY_SERIES[key]
        if isinstance(spec, tuple):
            return list(spec)
        return [str(s) for s in np.asarray(self.meta.get(spec, np.array([], dtype=np.str_)))]

    def units(self) -> dict[str, str]:
        """Array name -> unit, for every array the file of this recording holds (as in its
        ``units`` member)."""
        keys = [*_CORE, *(k for k, v in self.meta.items() if isinstance(v, np.ndarray))]
        return {k: UNITS.get(k, "1") for k in keys}

    # -- writing ----------------------------------------------------------------------------
    def arrays(self) -> dict[str, np.ndarray]:
        """Everything the .npz holds, by member name: ``format``, ``format_version``, ``t``,
        ``names``, ``V``, ``complete``, ``nonfinite``, the arrays of ``meta`` and ``units``."""
        arrays: dict[str, np.ndarray] = {
            "format": np.array(FORMAT),
            "format_version": np.array(FORMAT_VERSION),
            "t": np.asarray(self.t, dtype=np.float64),
            "names": np.array(self.names, dtype=np.str_),
            "V": np.asarray(self.V, dtype=np.float64).reshape(len(self.t), len(self.names)),
            "complete": np.array(self.complete),
            "nonfinite": np.array(self.nonfinite, dtype=np.str_),
        }
        for k, v in self.meta.items():
            if isinstance(v, np.ndarray) and k not in arrays:
                arrays[k] = v
        arrays["units"] = np.array(json.dumps(self.units(), sort_keys=True))
        return arrays

    def save(self, path: str | Path, flag: str = "output") -> Path:
        """Write the recording atomically (:mod:`sns_compiler.fileio`) as .npz or .csv, by the
        extension.

        Args:
            path: the output file.
            flag: the command-line flag (or description) that named it, for the messages.

        Returns:
            The path written.

        Raises:
            SNSError: an unknown extension, or a path that cannot be written.
        """
        fmt = output_format(path, flag)
        if fmt == "csv":
            return fileio.atomic_write_text(path, self.to_csv(), flag)
        return fileio.atomic_savez(path, self.arrays(), flag)

    def columns(self) -> list[tuple[str, str, np.ndarray]]:
        """(column name, unit, values per sample) of the table form: ``t``, then ``V:<neuron>``,
        then for a closed-loop run ``<array>:<label>`` for every per-sample body array."""
        cols: list[tuple[str, str, np.ndarray]] = [("t", "ms", np.asarray(self.t))]
        cols += [(f"V:{n}", "mV", self.V[:, i]) for i, n in enumerate(self.names)]
        for key in BODY_SERIES:
            if key in self.meta:
                a = np.asarray(self.meta[key])
                for j, lab in enumerate(self.labels(key)):
                    cols.append((f"{key}:{lab}", UNITS[key], a[:, j]))
        return cols

    def to_csv(self) -> str:
        """The table form as CSV text: two ``#`` lines (format and units), a header, one row per
        sample (``float`` repr: the values read back exactly)."""
        cols = self.columns()
        buf = io.StringIO()
        buf.write(f"# {FORMAT} {FORMAT_VERSION} (csv); complete={str(self.complete).lower()}\n")
        buf.write("# units: " + ", ".join(f"{n}={u}" for n, u, _ in cols) + "\n")
        buf.write(",".join(n for n, _, _ in cols) + "\n")
        data = [c[2].astype(np.float64) for c in cols]
        for r in range(len(self.t)):
            buf.write(",".join(repr(float(d[r])) for d in data) + "\n")
        return buf.getvalue()

    def to_pandas(self) -> Any:
        """The table form as a ``pandas.DataFrame`` indexed by ``t`` (ms); column units in
        ``df.attrs["units"]``. Needs the optional extra ``sns-compiler[pandas]``."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError(
                "Recording.to_pandas() needs pandas: pip install 'sns-compiler[pandas]'"
            ) from None
        cols = self.columns()
        df = pd.DataFrame({n: v for n, _, v in cols[1:]}, index=pd.Index(cols[0][2], name="t"))
        df.attrs["units"] = {n: u for n, u, _ in cols}
        return df

    # -- reading ----------------------------------------------------------------------------
    @classmethod
    def load(cls, path: str | Path) -> Recording:
        """Read a recording written by ``sns run`` or ``sns walk`` (.npz, format 1 or 2; a
        format-1 closed-loop file is converted to ms).

        Args:
            path: the .npz file.

        Returns:
            The recording.

        Raises:
            SNSError: naming the file, for a .csv (a table, not read back), a file that is
                missing, truncated, forged or another kind of archive, arrays of the wrong
                shape, or a newer format version.
        """
        if Path(str(path)).suffix.lower() == ".csv":
            raise SNSError.at(Loc(str(path)), "a .csv recording is a table for other tools and is not "
                              "read back", "the .npz of the same run (sns run --out run.npz)")
        z = fileio.load_npz(path, "recording", _EXPECTED, "record_bytes")
        where = Loc(str(path))
        version = 1
        if "format_version" in z:
            fv = z["format_version"]
            if fv.shape != () or fv.dtype.kind not in "iu":
                raise SNSError.at(where, "not a recording ('format_version' is not an integer)", _EXPECTED)
            version = int(fv)
            if version > FORMAT_VERSION or version < 2:
                raise SNSError.at(
                    where,
                    f"recording format version {version} is not readable by this sns-compiler "
                    f"(it reads versions 1 and {FORMAT_VERSION})",
                    "a recording of this version of sns-compiler, or a newer sns-compiler",
                )
        if version == 1 and "q" in z and "names" not in z:
            z = _from_closed_loop_v1(z)
        for key in ("t", "names", "V"):
            if key not in z:
                raise SNSError.at(where, f"not a recording (no array '{key}')", _EXPECTED)
        t, names, V = z["t"], z["names"], z["V"]
        if t.ndim != 1 or t.dtype.kind not in "fiu":
            raise SNSError.at(where, f"not a recording ('t' has shape {t.shape}, dtype {t.dtype})", _EXPECTED)
        if names.ndim != 1 or (names.dtype.kind != "U" and len(names)):
            raise SNSError.at(where, f"not a recording ('names' has shape {names.shape})", _EXPECTED)
        if V.ndim != 2 or V.shape != (len(t), len(names)) or V.dtype.kind not in "fiu":
            raise SNSError.at(
                where,
                f"not a recording ('V' has shape {V.shape}, expected ({len(t)}, {len(names)}))",
                _EXPECTED,
            )
        complete = z.get("complete", np.array(True))
        nonfinite = z.get("nonfinite", np.array(""))
        if complete.shape != () or complete.dtype.kind != "b" or nonfinite.shape != ():
            raise SNSError.at(where, "not a recording ('complete' is not a boolean)", _EXPECTED)
        skip = {*_CORE, "format", "format_version", "units"}
        extra = {k: v for k, v in z.items() if k not in skip}
        for key in BODY_SERIES:
            if key in extra and (extra[key].ndim != 2 or extra[key].shape[0] != len(t)):
                raise SNSError.at(where, f"not a recording ('{key}' has shape {extra[key].shape}, "
                                  f"expected ({len(t)}, ...))", _EXPECTED)
        return cls(t.astype(np.float64), [str(s) for s in names], V, extra, bool(complete), str(nonfinite))


def _from_closed_loop_v1(z: dict[str, Any]) -> dict[str, Any]:
    """A format-1 closed-loop archive (t, dt_physics, failed_at_s in s; no neuron traces) in
    format-2 terms."""
    out = dict(z)
    t = np.asarray(z["t"], dtype=np.float64)
    out["t"] = t * 1000.0
    out["names"] = np.array([], dtype=np.str_)
    out["V"] = np.zeros((len(t), 0))
    if "dt_physics" in z:
        out["dt_physics"] = np.asarray(z["dt_physics"], dtype=np.float64) * 1000.0
    if "failed_at_s" in z:
        out["failed_at"] = np.asarray(z.pop("failed_at_s"), dtype=np.float64) * 1000.0
        out.pop("failed_at_s", None)
    if "dt_neural_ms" in z:
        out["dt"] = out.pop("dt_neural_ms")
    out.pop("units", None)
    interrupted = bool(z.get("interrupted", np.array(False)))
    failure = str(z.get("failure", np.array("")))
    out["complete"] = np.array(not interrupted and not failure)
    return out


def body_recording(
    data: dict[str, np.ndarray],
    labels: dict[str, np.ndarray],
    names: list[str],
    V: np.ndarray,
    info: dict[str, Any],
) -> Recording:
    """A closed-loop :class:`Recording` from the body recorder's arrays and the neuron traces.

    Sample times are whole physics steps: they are written as (step number) × dt_physics in ms,
    so that the sum of many float steps in s does not show (200 ms, not 200.00000000000014).

    Args:
        data: the body recorder's arrays by name (``data["t"]`` in s, as the body works in s;
            the others in the units of :data:`UNITS`).
        labels: ``joint_names``, ``muscle_names`` and ``foot_names``.
        names: the recorded neurons.
        V: their membrane potentials (mV), one row per sample of ``data``.
        info: ``dt`` (ms), ``dt_physics`` (s; or ``dt_physics_ms`` in ms, preferred),
            ``record_every`` (neural steps), and optionally ``interrupted``, ``failure``,
            ``failed_at`` (s, NaN if none), ``foot_cap_saturations``, ``real_time_factor``,
            ``cpu_real_time_factor``, ``E_r`` and ``R`` (mV per recorded neuron).

    Returns:
        The recording, in ms; ``complete`` unless interrupted or failed.
    """
    meta: dict[str, Any] = {k: v for k, v in data.items() if k != "t"}
    meta.update(labels)
    failed_at = float(info.get("failed_at", math.nan))
    meta.update(
        dt=np.array(float(info["dt"])),
        dt_physics=np.array(float(info["dt_physics"]) * 1000.0),
        record_every=np.array(int(info["record_every"])),
        interrupted=np.array(bool(info.get("interrupted", False))),
        failure=np.array(str(info.get("failure") or "")),
        failed_at=np.array(failed_at * 1000.0),
        foot_cap_saturations=np.array(int(info.get("foot_cap_saturations", 0))),
        real_time_factor=np.array(float(info.get("real_time_factor", math.nan))),
        cpu_real_time_factor=np.array(float(info.get("cpu_real_time_factor", math.nan))),
    )
    for k in ("E_r", "R"):
        if k in info:
            meta[k] = np.asarray(info[k], dtype=np.float64)
    complete = not info.get("interrupted") and not info.get("failure")
    dt_ms = float(info.get("dt_physics_ms", float(info["dt_physics"]) * 1000.0))
    meta["dt_physics"] = np.array(dt_ms)
    t = np.rint(np.asarray(data["t"], dtype=np.float64) * 1000.0 / dt_ms) * dt_ms
    if math.isfinite(failed_at):
        meta["failed_at"] = np.array(round(failed_at * 1000.0 / dt_ms) * dt_ms)
    return Recording(t, list(names), V, meta, complete, "")
