"""Stage 4: tune all joints (in parallel), validate each in the body rig, write tuning.yaml.

Each joint is one task: 1-DOF tuning (:mod:`.optimize`) then one validation run in the body
leg rig (:mod:`.body_rig`) with the tuned parameters. Tasks run on a local process pool
(``--workers``, default 2) or on an existing Dask cluster (``--scheduler tcp://host:port``;
needs the optional extra ``pip install sns-compiler[dask]``). Finished joints are appended to
``tuning.partial.yaml`` (atomically) as they arrive, so an interrupted run keeps them; a new run
with the same budget, refine and pi_params resumes from that file (such joints are skipped).
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from ..errors import SNSError
from .common import TuningFile, locked, q, read_yaml, write_yaml
from .metrics import eq8
from .optimize import summary, tune_joint
from .stages import Body, gen_dir, load_body, rest_angles, run_muscles


def _metrics_list(m):
    return [
        {"rise": round(x.rise, 6), "overshoot": round(x.overshoot, 4), "settling": round(x.settling, 6)}
        for x in m
    ]


def tune_task(
    mapping_path: str,
    params_out: str,
    joint: str,
    budget: int,
    snap: dict | None = None,
    refine_evals: int = 0,
    pi_params: dict | None = None,
) -> dict:
    """Tune one joint in the 1-DOF rig, optionally refine it in the body rig, and measure the
    start and final parameters in both; returns a YAML-ready dict (runs in a worker)."""
    from .body_rig import refine, run_body_rig, validate
    from .optimize import cost_1dof
    from .rig import materialize
    from .specs import joint_specs
    from .stages import check_params_load

    lib = materialize(snap) if snap else None
    body = load_body(mapping_path)
    spec = joint_specs(body, Path(params_out), [joint], pi_params)[joint]
    rest = rest_angles(Path(params_out))
    r = tune_joint(spec, budget, lib=lib)
    mp = check_params_load(body, Path(params_out))
    t0 = time.perf_counter()
    m_pb_start, _ = validate(mp, spec, rest, r.start, lib=lib)
    m_pb_1dof, _ = validate(mp, spec, rest, r.best, lib=lib)
    final, n_ref = r.best, 0
    m_pb = m_pb_1dof
    if refine_evals > 0:
        final, m_pb, n_ref = refine(mp, spec, rest, r.best, refine_evals, lib=lib)
    validate(mp, spec, rest, final, lib=lib)
    peak = run_body_rig.last_peak  # type: ignore[attr-defined]
    m_1 = cost_1dof(spec, final, lib)
    t_pb = time.perf_counter() - t0

    def pq(p):
        return {
            "G_syn_P": q(p["G_P"], "uS"),
            "G_syn_I": q(p["G_I"], "uS"),
            "T_max_ext": q(p["T_ext"] * 1e-5, "N"),
            "T_max_flx": q(p["T_flx"] * 1e-5, "N"),
        }

    out = {
        "joint": joint,
        **pq(final),
        "g_int": "0.01 uS",
        "k_P": round(template_gain(final["G_P"]), 5),
        "k_I": round(template_gain(final["G_I"]), 5),
    }
    out.update(
        {
            "peak_tension_ext": q(float(peak[1]) * 1e-5, "N"),
            "peak_tension_flx": q(float(peak[0]) * 1e-5, "N"),
            "start": pq(r.start),
            "tuned_1dof": {
                **pq(r.best),
                "eq8_1dof": round(r.cost_best, 3),
                "eq8_body": round(eq8(m_pb_1dof), 3),
            },
            "budget": budget,
            "refine_evaluations": n_ref,
            "evaluations": r.n_eval,
            "eq8_start": round(r.cost_start, 3),
            "eq8_start_body": round(eq8(m_pb_start), 3),
            "eq8_tuned": round(eq8(m_1), 3),
            "eq8_body": round(eq8(m_pb), 3),
            "steps_1dof": _metrics_list(m_1),
            "steps_body": _metrics_list(m_pb),
            "summary_1dof": {k: round(v, 6) for k, v in summary(m_1).items()},
            "summary_body": {k: round(v, 6) for k, v in summary(m_pb).items()},
            "seconds_tune": round(r.seconds, 2),
            "seconds_body": round(t_pb, 2),
        }
    )
    return out


def template_gain(g: float, R: float = 20.0, dE: float = 220.0, G_m: float = 1.0) -> float:
    """The pi_controller template's k_P / k_I for a gain-synapse conductance g (µS): the inverse of
    rules.transmission, g = k·R·G_m/(dE − k·R)  ⇔  k = g·dE/(R·(G_m + g))."""
    return g * dE / (R * (G_m + g))


def _sha1(snap: dict[str, str]) -> str:
    import hashlib

    h = hashlib.sha1()
    for n in sorted(snap):
        h.update(n.encode() + b"\0" + snap[n].encode() + b"\0")
    return h.hexdigest()


def select_joints(body: Body, pattern: str | None) -> list[str]:
    """The joints ``--joints`` selects (comma-separated name patterns, :mod:`sns_compiler.names`),
    in the body's order; all joints without a pattern."""
    from ..names import select, split_patterns

    pats = split_patterns([pattern] if pattern else [])
    if not pats:
        return list(body.joints)
    idx = set(select(body.joints, pats, "--joints", "joint"))
    return [n for i, n in enumerate(body.joints) if i in idx]


def _executor(workers: int, scheduler: str | None):
    if scheduler:
        from ..dask_client import connect

        return connect(scheduler), "dask"
    return ProcessPoolExecutor(max_workers=workers), "pool"


def run_tune(
    body: Body,
    params_out: Path,
    fig_dir: Path,
    workers: int = 2,
    scheduler: str | None = None,
    joints: str | None = None,
    budget: int = 400,
    refine: int = 30,
    pi_params: dict | None = None,
    log=print,
) -> dict:
    """Stage 4 (``sns design tune``): tune the PI controller of every selected joint, validate it
    in the body leg rig, write ``tuning.yaml`` and regenerate the params file from it.

    Joints run as parallel tasks (:func:`tune_task`) on a local process pool or a Dask cluster.
    Each finished joint is saved to ``tuning.partial.yaml`` at once; joints found there with the
    same ``budget``, ``refine`` and ``pi_params`` are not tuned again (an interrupted run
    resumes). The results are merged into ``tuning.yaml`` under a lock (:func:`merge_results`),
    then stage 3 (:func:`sns_compiler.design.stages.run_muscles`) rewrites the params file with
    the tuned muscle strengths. A progress bar with an ETA counts the joints.

    Args:
        body: the loaded body (:func:`sns_compiler.design.stages.load_body`).
        params_out: the generated params file; ``tuning.yaml`` goes in its directory.
        fig_dir: the figures directory (for stage 3's figure).
        workers: local worker processes (ignored with ``scheduler``).
        scheduler: the address (``tcp://host:port``) of a running Dask scheduler, or None.
        joints: comma-separated joint name patterns (:mod:`sns_compiler.names`); None: all.
        budget: objective evaluations per joint in the 1-DOF tuning, at least 10.
        refine: body-rig evaluations per joint refining the 1-DOF optimum (0: validate only).
        pi_params: extra ``pi_controller`` template parameters (name -> value with unit, e.g.
            ``{"C": "2 nF"}``), recorded in ``tuning.yaml``.
        log: called with one line of text per event (default ``print``).

    Returns:
        The ``tuning.yaml`` document written: the settings, the wall time (s; a ``--joints``
        subset's goes under ``last_subset``) and per joint its parameters and step-response
        measures in both rigs.

    Raises:
        SNSError: a budget below 10, a ``joints`` pattern that matches no joint, a missing or
            invalid input of an earlier stage, dask not installed or its scheduler not
            reachable, or a generated file that does not load.
    """
    if budget < 10:
        raise SNSError.at(None, f"--budget {budget} is too small", "at least 10 evaluations per joint")
    sel = select_joints(body, joints)
    gdir = gen_dir(params_out)
    partial_path = gdir / "tuning.partial.yaml"
    final_path = gdir / "tuning.yaml"
    done: dict[str, Any] = {}
    if partial_path.is_file():
        prev = read_yaml(partial_path, "tuning.partial.yaml", TuningFile)
        done = {
            n: v
            for n, v in (prev.get("joints") or {}).items()
            if v.get("budget") == budget
            and v.get("refine") == refine
            and (v.get("pi_params") or {}) == dict(pi_params or {})
        }
    todo = [n for n in sel if n not in done]
    if len(todo) < len(sel):
        log(f"resuming: {len(sel) - len(todo)} joints from {partial_path}")
    t0 = time.perf_counter()
    from ..progress import Progress

    bar = Progress(len(sel), "tune", "joints", fmt="{:.0f}", every_s=0.0)
    bar.update(len(sel) - len(todo))

    def save_partial():
        # under the lock, merged with what other runs (other joints) wrote meanwhile
        with locked(final_path):
            others = {}
            if partial_path.is_file():
                others = read_yaml(partial_path, "tuning.partial.yaml", TuningFile)["joints"]
            write_yaml(
                partial_path,
                {"generated_by": "sns design tune (partial)", "joints": {**others, **done}},
                "PARTIAL results of 'sns design tune' (resumable)",
            )

    ex, kind = _executor(workers, scheduler)
    try:
        from .rig import library_snapshot

        snap = library_snapshot()
        args = (str(body.mapping_path), str(Path(params_out).resolve()))
        if kind == "dask":
            from distributed import as_completed as das_completed

            futs = {
                ex.submit(tune_task, *args, n, budget, snap, refine, pi_params, pure=False): n for n in todo
            }
            it = das_completed(list(futs))
        else:
            futs = {ex.submit(tune_task, *args, n, budget, snap, refine, pi_params): n for n in todo}
            it = as_completed(futs)
        k = len(sel) - len(todo)
        for f in it:
            res = f.result()
            n = res.pop("joint")
            res["refine"] = refine
            res["pi_params"] = dict(pi_params or {})
            done[n] = res
            save_partial()
            k += 1
            s1, s2 = res["summary_1dof"], res["summary_body"]
            r1 = f"{1000 * s1['rise_max']:5.1f}/{1000 * s2['rise_max']:5.1f}"
            o1 = f"{s1['overshoot_max']:5.2f}/{s2['overshoot_max']:5.2f}"
            t1 = f"{1000 * s1['settling_max']:5.1f}/{1000 * s2['settling_max']:5.1f}"
            sec = res["seconds_tune"] + res["seconds_body"]
            log(
                f"[{k:2d}/{len(sel)}] {n:9s} eq8 {res['eq8_start']:9.0f} -> {res['eq8_tuned']:8.0f} "
                f"(body rig {res['eq8_body']:8.0f}); 1-DOF/body rig: rise {r1} ms, os {o1} %, "
                f"settle {t1} ms ({sec:.1f} s)"
            )
            bar.update(k)
    finally:
        bar.close()
        if kind == "dask":
            ex.close()
        else:
            ex.shutdown(wait=True, cancel_futures=True)
    wall = time.perf_counter() - t0
    head = {
        "budget": budget,
        "refine": refine,
        "pi_params": dict(pi_params or {}),
        "workers": workers if kind == "pool" else f"dask {scheduler}",
        "pi_library_sha1": _sha1(snap),
        "rig_engine": body.engine,
    }
    data = merge_results(final_path, partial_path, done, sel, body.joints, head, wall)
    log(f"tuned {len(todo)} joints in {wall:.1f} s wall ({kind}); wrote {final_path}")
    run_muscles(body, params_out, fig_dir, log=log)
    return data


def merge_results(
    final_path: Path,
    partial_path: Path,
    done: dict[str, Any],
    sel: list[str],
    all_joints: list[str],
    head: dict[str, Any],
    wall: float,
) -> dict[str, Any]:
    """Merge this run's joints into tuning.yaml, read and written under a lock (fcntl.flock on
    ``tuning.yaml.lock``), so that two runs on different joints at once both keep their results;
    remove this run's joints from the partial file. A ``--joints`` subset keeps the full run's
    ``wall_time_s`` (none when no full run was recorded) and records its own under
    ``last_subset``."""
    full = set(sel) >= set(all_joints)
    with locked(final_path):
        old: dict[str, Any] = {}
        if final_path.is_file():
            old = read_yaml(final_path, "tuning.yaml", TuningFile)
        merged = dict(old.get("joints") or {})
        merged.update(done)
        order = [n for n in all_joints if n in merged]
        data = {
            "generated_by": "sns design tune",
            **{k: head[k] for k in ("budget", "refine", "pi_params")},
            # a subset's time is never the full tuning's: kept from the last full run, else none
            "wall_time_s": round(wall, 1) if full else old.get("wall_time_s"),
            **{k: head[k] for k in ("workers", "pi_library_sha1")},
            # the engine of the body rig the joints were validated in (the mapping's)
            "rig_engine": head.get("rig_engine", old.get("rig_engine")),
            "joints": {n: merged[n] for n in order},
        }
        if not full:
            data["last_subset"] = {"joints": list(sel), "wall_time_s": round(wall, 1)}
        write_yaml(final_path, data, "GENERATED by 'sns design tune' -- do not edit")
        if partial_path.is_file():
            rest = {
                n: v
                for n, v in read_yaml(partial_path, "tuning.partial.yaml", TuningFile)["joints"].items()
                if n not in done
            }
            if rest:
                write_yaml(
                    partial_path,
                    {"generated_by": "sns design tune (partial)", "joints": rest},
                    "PARTIAL results of 'sns design tune' (resumable)",
                )
            else:
                partial_path.unlink()
    return data
