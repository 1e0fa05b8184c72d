"""Running a sweep: build each variant, run it (batched when open loop), measure, and keep the table.

A :class:`SweepJob` holds everything a worker needs (plain, picklable data); :func:`run_chunk`
runs a list of variants in one process and returns their rows. Open-loop variants whose compiled
structure agrees run together in the batched kernel (:mod:`sns_compiler.kernel_batched`);
closed-loop variants run one by one. :func:`run_sweep` hands chunks to the current process, a
process pool (``workers``) or a Dask scheduler, writes the table atomically after every chunk,
shows progress with an ETA, and skips the variants a previous table already holds (``resume``).
"""

from __future__ import annotations

import contextlib
import math
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import Loc, SNSError
from .measures import Measure, Walk, evaluate, parse_measure, result_of
from .spec import value_text, variant_key
from .table import read_table, write_table

# The rule below: where benchmarks/kernel.py --batched (six runs on 2026-12-23, ratios of
# variants per second against K separate Simulator runs, 50 ms runs) found batching faster.
#: weight bytes of one batch (K variants × 16 B per synapse) above which variants whose weights
#: differ are not batched together (rows of 10 synapses: 1e3 synapses 1.42-1.48x at K = 16,
#: 1.46-1.86x at K = 64 (1 MB); 1e4 synapses 1.13-1.25x at K = 16 and 32 (2.5 and 5 MB),
#: 0.86-1.26x at K = 64 (10 MB))
WEIGHT_BYTES = 4 * 2**20
#: rows of more synapses than this (kernel.SEGMENT_ROW) the serial kernel sums per reversal
#: potential (12 B a synapse), the batched one per synapse and variant. Variants with weights of
#: their own are then not batched at all (rows of 30: 0.57-0.90x at K = 8 and 64; rows of 100,
#: 20 ms runs: 0.39-0.66x), and those that share them only in batches of LONG_ROW_MIN_BATCH or
#: more (rows of 100: 0.65-0.72x at K = 8, 0.85-0.93x at K = 16 and 32, 1.37-1.97x at K = 64)
LONG_ROW = 16
LONG_ROW_MIN_BATCH = 64
#: networks of at least this many synapses run batches of fewer than MIN_BATCH variants as
#: separate runs: shared weights 0.37-0.95x at K = 2 and 4 (1e3-1e5 synapses), 1.02-1.23x at
#: K = 8 on rows of 10; own weights at K = 8 0.89-0.91x on 1e4 synapses, 0.90-1.09x on 1e3; the
#: CPG (2 synapses) gains 1.01x at K = 2, 1.69x at K = 4 (1 s runs, one run)
MIN_BATCH_SYNAPSES = 1000
MIN_BATCH = 16


@dataclass
class SweepJob:
    """What every variant of a sweep shares (times in ms)."""

    network: str
    measures: list[str]
    duration: float
    units: dict[str, str]  # swept parameter -> canonical unit of its values
    net_params: list[str]  # swept parameters that are network parameters
    stim_templates: list[str] = field(default_factory=list)  # --stim texts with {name} placeholders
    fixed: dict[str, str] = field(default_factory=dict)  # network parameters fixed for the sweep
    dt: float | None = None
    record: list[str] | None = None
    record_every: int = 1
    body: str | None = None
    allow_outside: bool = False
    batch: int = 64
    sources: dict[str, str] = field(default_factory=dict)  # the network's files -> SHA-256

    @property
    def signature(self) -> str:
        """A digest of everything a row's result depends on besides its parameter values."""
        import hashlib
        import json

        keys = ("network", "measures", "duration", "units", "net_params", "stim_templates", "fixed", "dt",
                "record", "record_every", "body", "sources")  # fmt: skip
        text = json.dumps({k: getattr(self, k) for k in keys}, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def closed_loop(self) -> bool:
        """Variants run on a body (one per task)."""
        return self.body is not None


def _message(exc: BaseException) -> str:
    if isinstance(exc, SNSError):
        return "; ".join(str(d) for d in exc.diagnostics)
    return f"{type(exc).__name__}: {exc}"


def stimuli_of(job: SweepJob, net: Any, values: dict[str, float]) -> list[dict[str, Any]]:
    """The network file's stimuli plus the --stim templates with this variant's values filled in."""
    from ..stimuli import parse_cli_stimulus

    out = list(net.meta.get("stimuli", []))
    for text in job.stim_templates:
        for name, v in values.items():
            text = text.replace("{" + name + "}", value_text(v, job.units.get(name, "")))
        out.append(parse_cli_stimulus(text, net.input_names, list(net.ch_scale)))
    return out


_BASE: dict[tuple, Any] = {}


def base_network(job: SweepJob) -> Any:
    """The network with the sweep's fixed values, compiled once per process (the variants are
    made from it by value-only changes, :func:`sns_compiler.provenance.apply_values`)."""
    from .. import compile_file

    key = (job.network, tuple(sorted(job.fixed.items())), job.allow_outside)
    if key not in _BASE:
        _BASE.clear()
        _BASE[key] = compile_file(job.network, job.fixed)
    return _BASE[key]


def build(job: SweepJob, values: dict[str, float]) -> tuple[Any, list[dict[str, Any]]]:
    """The compiled network and stimuli of one variant: the base network with the variant's
    parameter values applied (bit-identical to elaborating the files with them)."""
    from ..provenance import apply_values

    params = {name: value_text(values[name], job.units.get(name, "")) for name in job.net_params}
    base = base_network(job)
    net = apply_values(base, params) if params else base
    return net, stimuli_of(job, net, values)


def _row(index: int, values: dict[str, float], wall: float, sweep: str = "") -> dict[str, Any]:
    return {
        "variant": index,
        **values,
        "status": "ok",
        "error": "",
        "wall_s": wall,
        "sweep": sweep,
        "key": variant_key(values),
    }


def _fail(row: dict[str, Any], exc: BaseException | str) -> dict[str, Any]:
    row["status"] = "failed"
    row["error"] = exc if isinstance(exc, str) else _message(exc)
    return row


def _longest_row(net: Any) -> int:
    """The most synapses onto one neuron of a compiled network."""
    return int(np.diff(net.indptr).max()) if len(net.indptr) > 1 else 0


def _pays(grp: list) -> bool:
    """Whether a batch of these variants (items of :func:`_open_loop`) is faster than separate
    runs: a network of fewer than MIN_BATCH_SYNAPSES synapses, or enough variants."""
    net = grp[0][2]
    if net.syn_w.shape[1] < MIN_BATCH_SYNAPSES:
        return True
    return len(grp) >= (LONG_ROW_MIN_BATCH if _longest_row(net) > LONG_ROW else MIN_BATCH)


def _open_loop(
    job: SweepJob, measures: list[Measure], built: list[tuple[int, dict[str, float], Any, list, float]]
) -> list[dict[str, Any]]:
    from ..kernel_batched import BatchedSimulator, structure_difference
    from ..simulator import Simulator

    rows: list[dict[str, Any]] = []
    groups: list[list[tuple[int, dict[str, float], Any, list, float]]] = []
    own_weights: list[bool] = []  # per group: do its variants' weights differ?
    for item in built:
        grp = groups[-1] if groups else None
        if grp and len(grp) < job.batch and not structure_difference(grp[0][2], item[2]):
            # variants with weights of their own stream K·16 bytes per synapse: beyond the caches,
            # or on long rows, that is slower than separate runs (benchmarks/kernel.py), so such
            # batches stay small or are not made
            ref = grp[0][2]
            varies = own_weights[-1] or not np.array_equal(item[2].syn_w, ref.syn_w)
            if not varies or (
                (len(grp) + 1) * 16 * ref.syn_w.shape[1] <= WEIGHT_BYTES
                and _longest_row(ref) <= LONG_ROW
            ):
                grp.append(item)
                own_weights[-1] = varies
                continue
        groups.append([item])
        own_weights.append(False)
    # small batches of larger networks are slower than separate runs: split them
    groups = [part for grp in groups for part in ([grp] if _pays(grp) else [[item] for item in grp])]
    for grp in groups:
        t0 = time.perf_counter()
        try:
            if len(grp) > 1:
                recs = BatchedSimulator([g[2] for g in grp], job.dt).run(
                    job.duration, job.record, [g[3] for g in grp], job.record_every
                )
            else:
                recs = [
                    Simulator(grp[0][2], job.dt).run(job.duration, job.record, grp[0][3], job.record_every)
                ]
        except SNSError as exc:
            rows += [
                _fail(_row(i, v, b + (time.perf_counter() - t0) / len(grp), job.signature), exc)
                for i, v, _, _, b in grp
            ]
            continue
        share = (time.perf_counter() - t0) / len(grp)
        for (i, v, net, _, b), rec in zip(grp, recs, strict=True):
            if not rec.complete and not rec.nonfinite:
                raise KeyboardInterrupt
            m0 = time.perf_counter()
            row = _row(i, v, 0.0, job.signature)
            try:
                if rec.nonfinite:
                    raise SNSError.at(None, rec.nonfinite)
                row.update(evaluate(measures, result_of(net, rec), False))
            except Exception as exc:  # noqa: BLE001 - a failing variant is a row, not the end of a sweep
                _fail(row, exc)
            row["wall_s"] = b + share + (time.perf_counter() - m0)
            rows.append(row)
    return rows


def _closed_loop(
    job: SweepJob, measures: list[Measure], item: tuple[int, dict[str, float], Any, list, float]
) -> dict[str, Any]:
    from ..body.closed_loop import run_closed_loop
    from ..body.mapping import load_mapping

    i, v, net, stims, b = item
    t0 = time.perf_counter()
    row = _row(i, v, 0.0, job.signature)
    try:
        mp = load_mapping(job.body)  # type: ignore[arg-type]
        res = run_closed_loop(net, mp, job.duration, progress=False, stimuli=stims)
        if res.interrupted:
            raise KeyboardInterrupt
        if res.failure is not None:
            raise SNSError.at(None, f"the closed-loop run failed: {res.failure}")
        row.update(evaluate(measures, Walk(res.data, [f.name for f in mp.feet]), True))
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001
        _fail(row, exc)
    row["wall_s"] = b + time.perf_counter() - t0
    return row


def run_chunk(job: SweepJob, chunk: list[tuple[int, dict[str, float]]]) -> list[dict[str, Any]]:
    """Build, run and measure ``chunk`` (variant index, values) in this process; one row each."""
    from ..fileio import confined

    measures = [parse_measure(t) for t in job.measures]
    rows: list[dict[str, Any]] = []
    built = []
    with confined(job.allow_outside):
        for i, values in chunk:
            t0 = time.perf_counter()
            try:
                net, stims = build(job, values)
            except Exception as exc:  # noqa: BLE001
                rows.append(_fail(_row(i, values, time.perf_counter() - t0, job.signature), exc))
                continue
            built.append((i, values, net, stims, time.perf_counter() - t0))
        if job.closed_loop:
            rows += [_closed_loop(job, measures, item) for item in built]
        else:
            rows += _open_loop(job, measures, built)
    return sorted(rows, key=lambda r: r["variant"])


# ---------------------------------------------------------------------------- progress
class Progress:
    """``done/total`` with failures, elapsed time and ETA on stderr (tqdm when installed)."""

    def __init__(self, total: int, already: int = 0, stream: Any = None, enabled: bool = True) -> None:
        self.total, self.done, self.failed = total, already, 0
        self.start_done = already
        self.t0 = time.perf_counter()
        self.last = 0.0
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.bar = None
        if enabled:
            try:
                from tqdm import tqdm

                self.bar = tqdm(
                    total=total, initial=already, unit="variant", file=self.stream, dynamic_ncols=True
                )
            except ImportError:
                pass

    def update(self, rows: list[dict[str, Any]]) -> None:
        """Count finished rows and redraw (at most every 0.5 s, always at the end)."""
        self.done += len(rows)
        self.failed += sum(r["status"] != "ok" for r in rows)
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.update(len(rows))
            self.bar.set_postfix(failed=self.failed)
            return
        now = time.perf_counter()
        if now - self.last < 0.5 and self.done < self.total:
            return
        self.last = now
        el = now - self.t0
        new = self.done - self.start_done
        eta = el / new * (self.total - self.done) if new else math.inf
        end = "\r" if getattr(self.stream, "isatty", lambda: False)() and self.done < self.total else "\n"
        self.stream.write(
            f"sweep: {self.done}/{self.total} variants ({100 * self.done / max(self.total, 1):.0f} %),"
            f" {self.failed} failed, {el:.1f} s elapsed, ETA {eta:.1f} s{end}"
        )
        self.stream.flush()

    def close(self) -> None:
        """Close the tqdm bar, if one is shown."""
        if self.bar is not None:
            self.bar.close()


# ---------------------------------------------------------------------------- driver
def chunks(job: SweepJob, todo: list[tuple[int, dict[str, float]]], parallel: int) -> list[list[Any]]:
    """Tasks: one variant each in closed loop; open loop up to ``batch``, spread over ``parallel``."""
    if job.closed_loop:
        return [[t] for t in todo]
    size = max(1, min(job.batch, math.ceil(len(todo) / max(parallel, 1)) if parallel > 1 else job.batch))
    return [todo[k : k + size] for k in range(0, len(todo), size)]


@contextlib.contextmanager
def _executor(workers: int, scheduler: str | None) -> Iterator[tuple[Any, str]]:
    if scheduler:
        from ..dask_client import connect

        client = connect(scheduler)
        try:
            yield client, "dask"
        finally:
            client.close()
    elif workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        ex = ProcessPoolExecutor(max_workers=workers)
        try:
            yield ex, "pool"
        finally:
            ex.shutdown(wait=True, cancel_futures=True)
    else:
        yield None, "local"


def run_sweep(
    job: SweepJob,
    variants: list[dict[str, float]],
    out: str,
    params: list[str],
    resume: bool = False,
    retry_failed: bool = False,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    log: Callable[[str], None] = print,
) -> tuple[list[dict[str, Any]], bool]:
    """Run every variant not already in ``out`` (with ``resume``); returns (rows, complete).

    The table is rewritten atomically after every finished chunk, so an interruption (Ctrl-C,
    SIGTERM) keeps every finished row; rerunning with ``resume`` skips them.
    """
    rows: list[dict[str, Any]] = []
    if resume:
        with contextlib.suppress(FileNotFoundError):
            import os

            if os.path.exists(out):
                rows = read_table(out)
        keys = {variant_key(v): i for i, v in enumerate(variants)}
        sig = job.signature
        other = [r for r in rows if r.get("sweep") != sig]
        if other:
            raise SNSError.at(
                Loc("--out"),
                f"--out {out!r} holds {len(other)} rows of another sweep (the network files, --measure, "
                "--duration, --dt, --stim, --set, --record or --body differ)",
                "the command that wrote it, or --force to start the table again",
            )
        foreign = [r for r in rows if r["key"] not in keys]
        if foreign:
            raise SNSError.at(
                Loc("--out"),
                f"--out {out!r} holds {len(foreign)} rows whose values are not in this sweep "
                f"(e.g. {foreign[0]['key']})",
                "the same --param specs as the command that wrote it, or another --out",
            )
        kept = []
        for r in rows:
            if r["key"] in keys and (r["status"] == "ok" or not retry_failed):
                r["variant"] = keys[r["key"]]
                kept.append(r)
        rows = kept
        if rows:
            log(f"resuming: {len(rows)} of {len(variants)} variants already in {out}")
    done = {r["key"] for r in rows}
    todo = [(i, v) for i, v in enumerate(variants) if variant_key(v) not in done]
    bar = Progress(len(variants), len(rows), enabled=progress)
    complete = True
    try:
        with _executor(workers, scheduler) as (ex, kind):
            parallel = workers if kind == "pool" else 1
            if kind == "dask":
                parallel = max(1, len(ex.scheduler_info().get("workers", {})))
            tasks = chunks(job, todo, parallel)
            if kind == "local":
                results: Iterator[list[dict[str, Any]]] = (run_chunk(job, c) for c in tasks)
            elif kind == "pool":
                from concurrent.futures import as_completed

                futs = [ex.submit(run_chunk, job, c) for c in tasks]
                results = (f.result() for f in as_completed(futs))
            else:
                from distributed import as_completed as das_completed

                futs = [ex.submit(run_chunk, job, c, pure=False) for c in tasks]
                results = (f.result() for f in das_completed(futs))
            for got in results:
                rows += got
                write_table(out, params, rows)
                bar.update(got)
    except KeyboardInterrupt:
        complete = False
    finally:
        bar.close()
    if not todo and not rows:
        write_table(out, params, rows)
    return sorted(rows, key=lambda r: r["variant"]), complete
