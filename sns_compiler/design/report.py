"""Stage 5: the table of all joints after tuning, Figure 9 (worst joint, before/after) and
Figure 5 (P only against PI on a real joint), from the body leg rig."""

from __future__ import annotations

import statistics
from pathlib import Path

import numpy as np

from .. import fileio
from .common import TuningFile, atomic_write_text, read_yaml, save_figure
from .rig import reference
from .stages import Body, check_params_load, gen_dir, rest_angles


def _p(v: str) -> float:
    return float(str(v).split()[0])


def _params(entry: dict, which: str = "tuned") -> dict:
    e = entry if which == "tuned" else entry["start"]
    return {
        "G_P": _p(e["G_syn_P"]),
        "G_I": _p(e["G_syn_I"]),
        "T_ext": _p(e["T_max_ext"]) * 1e5,
        "T_flx": _p(e["T_max_flx"]) * 1e5,
    }


def table_rows(tuning: dict) -> list[dict]:
    """One row per joint of a tuning.yaml (as read by :func:`.common.read_yaml`): the worst rise
    (s), overshoot (%) and settling (s) in the 1-DOF and the body rig, the median body-rig
    rise (s), eq. (8) before and after, and T_max and peak tensions as the file's strings
    (``"… N"``)."""
    rows = []
    for n, e in tuning["joints"].items():
        s1, s2 = e["summary_1dof"], e["summary_body"]
        rise_med = statistics.median(x["rise"] for x in e["steps_body"])
        rows.append(
            {
                "joint": n,
                "rise_1dof": s1["rise_max"],
                "os_1dof": s1["overshoot_max"],
                "settle_1dof": s1["settling_max"],
                "rise": s2["rise_max"],
                "rise_median": rise_med,
                "os": s2["overshoot_max"],
                "settle": s2["settling_max"],
                "eq8": e["eq8_body"],
                "eq8_1dof": e["eq8_tuned"],
                "eq8_start": e["eq8_start"],
                "eq8_start_body": e.get("eq8_start_body", float("nan")),
                "peak": (e.get("peak_tension_ext", "nan N"), e.get("peak_tension_flx", "nan N")),
                "T_max": (e["T_max_ext"], e["T_max_flx"]),
            }
        )
    return rows


def run_report(body: Body, params_out: Path, fig_dir: Path, log=print) -> dict:
    """Stage 5 (``sns design report``): the tuning table and Figures 9 and 5.

    Reads tuning.yaml beside ``params_out``, writes ``tuning_table.md``, ``fig9_worst_joint.png``
    (the joint with the largest eq. (8) in the body rig, start against tuned values) and
    ``fig5_p_vs_pi.png`` (that joint with the integral path off, and with it) into ``fig_dir``,
    re-running the body leg rig three times.

    Args:
        body: the body, from :func:`.stages.load_body`.
        params_out: the generated params file the mapping imports.
        fig_dir: the directory of the table and figures (created if missing).
        log: where progress lines go.

    Returns:
        The summary: joint count, median rise (ms), largest overshoot (%), worst joint and its
        eq. (8), tuning wall time (s), joints whose template gains exceed the template's bound,
        and the final tracking errors (rad) with P only and with PI.

    Raises:
        SNSError: tuning.yaml or the params file is missing or invalid.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .body_rig import run_body_rig
    from .specs import joint_specs

    tuning = read_yaml(gen_dir(params_out) / "tuning.yaml", "tuning.yaml (run 'sns design tune')", TuningFile)
    rows = table_rows(tuning)
    fileio.output_directory(fig_dir, "--figures")
    lines = [
        "| joint | rise (ms) max / median | overshoot max (%) | settling max (ms) | eq. 8 body rig "
        "| eq. 8 start (body rig) | 1-DOF: rise / overshoot / settling | eq. 8 1-DOF start → final "
        "| T_max ext / flx (N) | peak tension ext / flx (N) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['joint']} | {1000 * r['rise']:.1f} / {1000 * r['rise_median']:.1f} | {r['os']:.2f} | "
            f"{1000 * r['settle']:.1f} | {r['eq8']:.0f} | {r['eq8_start_body']:.0f} | "
            f"{1000 * r['rise_1dof']:.1f} / {r['os_1dof']:.2f} / "
            f"{1000 * r['settle_1dof']:.1f} | {r['eq8_start']:.0f} → {r['eq8_1dof']:.0f} | "
            f"{_p(r['T_max'][0]):.3g} / {_p(r['T_max'][1]):.3g} | "
            f"{_p(r['peak'][0]):.3g} / {_p(r['peak'][1]):.3g} |"
        )
    all_rise = [x["rise"] for e in tuning["joints"].values() for x in e["steps_body"]]
    med_rise = statistics.median(all_rise)
    max_os = max(r["os"] for r in rows)
    worst = max(rows, key=lambda r: r["eq8"])
    from .tune import template_gain

    k_max = _template_gain_max()
    over = [
        n
        for n, e in tuning["joints"].items()
        if max(template_gain(_p(e["G_syn_P"])), template_gain(_p(e["G_syn_I"]))) > k_max
    ]
    summary = {
        "joints": len(rows),
        "median_rise_ms": round(1000 * med_rise, 2),
        "max_overshoot_pct": round(max_os, 3),
        "worst_joint": worst["joint"],
        "worst_eq8": worst["eq8"],
        "wall_time_s": tuning.get("wall_time_s"),
        f"joints_with_template_gain_above_{k_max:g}": over,
    }
    lines += [
        "",
        f"median rise time over all steps (body rig): {summary['median_rise_ms']} ms; "
        f"max overshoot: {max_os:.2f} %; worst joint (eq. 8 in the body rig): {worst['joint']}; "
        f"tuning wall time: {summary['wall_time_s']} s",
    ]
    atomic_write_text(fig_dir / "tuning_table.md", "\n".join(lines) + "\n")
    for ln in lines[-1:]:
        log(ln)
    # Figure 9: worst joint before/after, Figure 5: P only against PI on the same joint
    name = worst["joint"]
    spec = joint_specs(body, params_out, [name], tuning.get("pi_params") or {})[name]
    rest = rest_angles(params_out)
    entry = tuning["joints"][name]
    from .rig import library_snapshot, materialize

    lib = materialize(library_snapshot())
    runs = {}
    for label, p, gi in (
        ("before (start values)", _params(entry, "start"), None),
        ("after (tuned)", _params(entry), None),
        ("P only (integral path off)", _params(entry), 0.0),
    ):
        mp = check_params_load(body, params_out)
        pp = dict(p)
        if gi is not None:
            runs[label] = run_body_rig(
                mp, spec, rest, pp["G_P"], 0.0, pp["T_ext"], pp["T_flx"], g_int=0.0, lib=lib
            )
        else:
            runs[label] = run_body_rig(
                mp, spec, rest, pp["G_P"], pp["G_I"], pp["T_ext"], pp["T_flx"], lib=lib
            )
    cmd, _ = reference(spec)
    t = runs["after (tuned)"][0]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    ax.plot(t, cmd, "k--", lw=1, label="commanded")
    for label in ("before (start values)", "after (tuned)"):
        ax.plot(t, runs[label][1], label=label)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"{name} angle (rad)")
    ax.set_title(f"Fig. 9: worst joint {name}, body leg rig, before / after tuning", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, fig_dir / "fig9_worst_joint.png", dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4), sharey=True)
    for ax, label in zip(axes, ("P only (integral path off)", "after (tuned)"), strict=True):
        ax.plot(t, cmd, "k--", lw=1, label="commanded")
        ax.plot(t, runs[label][1], color="C1" if "P only" in label else "C2", label="perceived")
        ax.set_title(("(a) P only" if "P only" in label else "(b) PI") + f", {name}", fontsize=10)
        ax.set_xlabel("t (s)")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("angle (rad)")
    fig.suptitle("Fig. 5: importance of the integral part (body leg rig)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, fig_dir / "fig5_p_vs_pi.png", dpi=110)
    plt.close(fig)
    ss = {}
    for label in ("P only (integral path off)", "after (tuned)"):
        th = runs[label][1]
        ss[label] = float(np.abs(th[-1] - cmd[-1]))
    summary["steady_error_P_only_rad"] = round(ss["P only (integral path off)"], 5)
    summary["steady_error_PI_rad"] = round(ss["after (tuned)"], 5)
    log(
        f"worst joint {name}: figures {fig_dir / 'fig9_worst_joint.png'}, {fig_dir / 'fig5_p_vs_pi.png'}; "
        f"final error P only {ss['P only (integral path off)']:.4f} rad, PI {ss['after (tuned)']:.4f} rad"
    )
    log(f"wrote {fig_dir / 'tuning_table.md'}")
    return summary


def _template_gain_max() -> float:
    """The upper bound of k_P and k_I declared in networks/lib/pi_controller.yaml (10 if absent)."""
    from ..resources import library_dir as _library_dir
    from ..yamlio import load_yaml

    lib = _library_dir() / "pi_controller.yaml"
    try:
        data, _ = load_yaml(lib)
        params = data["templates"]["pi_controller"]["params"]
        return float(min(params["k_P"]["max"], params["k_I"]["max"]))
    except Exception:  # noqa: BLE001 - a missing or edited library falls back to the default
        return 10.0
