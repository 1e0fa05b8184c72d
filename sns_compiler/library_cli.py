"""``sns lib``: list the functional-subnetwork library, wrap a template, draw and plot it.

    sns lib                      every template in networks/lib with its parameters and ports
    sns lib NAME                 one template in detail (doc, parameters with units and bounds, ports)
    sns lib NAME --wrap          print a network file instantiating NAME (feed it to sns graph/run)
    sns lib figures --out DIR    diagrams of every template (as ``sns graph`` draws them) and the
                                 plots of docs/library.md: CPG traces, PI step responses with and
                                 without the integral path, integrator saturation; prints the
                                 measured and predicted numbers

The library directory is the shipped ``networks/lib`` (:mod:`sns_compiler.resources`), or ``--dir``.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path
from typing import Any

from . import fileio
from .errors import Loc, SNSError


def default_dir() -> Path:
    """The shipped library (:func:`sns_compiler.resources.library_dir`), wherever installed."""
    from .resources import library_dir

    return library_dir()


def catalogue(directory: Path) -> dict[str, tuple[Path, Any]]:
    """The templates defined in the ``*.yaml`` files of a library directory.

    Args:
        directory: the library directory (not searched recursively).

    Returns:
        Template name -> (the file that defines it, its Template model), files in name order.

    Raises:
        SNSError: a library file that does not load.
    """
    from .loader import Loader

    out: dict[str, tuple[Path, Any]] = {}
    for path in sorted(directory.glob("*.yaml")):
        src = Loader().load(path)
        for name, tpl in src.model.templates.items():
            out[name] = (path, tpl)
    return out


def _ports(tpl: Any) -> list[tuple[str, str, str, str]]:
    rows = []
    for name, spec in tpl.ports.items():
        if isinstance(spec, str):
            rows.append((name, "inout", spec, ""))
        else:
            rows.append((name, spec.dir, spec.neuron, spec.doc or ""))
    return rows


def _list(directory: Path) -> int:
    from .testing import template_params

    cat = catalogue(directory)
    if not cat:
        print(f"no templates in {directory}")
        return 0
    for name, (path, tpl) in cat.items():
        params = ", ".join(
            f"{p.name}={p.default if p.default is not None else '?'}" for p in template_params(path, name)
        )
        ports = ", ".join(f"{n}({d})" for n, d, _, _ in _ports(tpl))
        print(f"{name}  [{path.name}]")
        print(f"    params: {params or '-'}")
        print(f"    ports:  {ports or '-'}")
    return 0


def _show(directory: Path, name: str) -> int:
    from .errors import did_you_mean
    from .testing import template_params

    cat = catalogue(directory)
    if name not in cat:
        raise SNSError.at(
            Loc("sns lib"),
            f"no template '{name}' in {directory}{did_you_mean(name, list(cat))}",
            "one of: " + ", ".join(cat),
        )
    path, tpl = cat[name]
    print(f"{name}  ({path})")
    if tpl.doc:
        print(f"  {' '.join(tpl.doc.split())}")
    print("  parameters:")
    for p in template_params(path, name):
        bounds = ""
        if p.min is not None or p.max is not None:
            bounds = f" [{p.min if p.min is not None else ''} .. {p.max if p.max is not None else ''}]"
        unit = f" ({p.unit})" if p.unit else ""
        print(f"    {p.name:<12} = {p.default!s:<12}{unit}{bounds}  {p.doc}")
    print("  ports:")
    for n, d, neuron, doc in _ports(tpl):
        print(f"    {n:<10} {d:<6} -> {neuron:<12} {doc}")
    return 0


def cmd_lib(args: argparse.Namespace) -> int:
    """``sns lib``: list the library's templates, show one, print or write a network wrapping
    one (``--wrap``), or draw the figures of docs/library.md (``sns lib figures --out DIR``).

    The listing gives each template's file, parameters with defaults and ports; one template
    shows its doc, every parameter with its default, unit, bounds and doc, and every port with
    its direction and neuron.

    Args:
        args: the parsed command line (``name``, ``dir``, ``out``, ``wrap``).

    Returns:
        The exit status, 0.

    Raises:
        SNSError: a library directory that does not exist, an unknown template name (with a
            suggestion), ``--wrap`` without a name or with ``figures``, ``figures`` without
            ``--out``, ``--out`` without ``figures`` or ``--wrap``, a ``--wrap --out`` file that
            is not .yaml, or a problem in a library file.
    """
    directory = Path(args.dir) if args.dir else default_dir()
    if not directory.is_dir():
        raise SNSError.at(Loc("--dir"), f"library directory '{directory}' not found", "networks/lib")
    if args.name == "figures":
        if args.wrap:
            raise SNSError.at(Loc("--wrap"), "--wrap applies to a template, not to 'figures'",
                              "sns lib NAME --wrap")
        if not args.out:
            raise SNSError.at(Loc("--out"), "sns lib figures needs --out DIR", "e.g. --out build/figures")
        return figures(directory, Path(args.out))
    if args.out and not args.wrap:
        raise SNSError.at(Loc("--out"), "--out applies to 'sns lib figures --out DIR' and to "
                          "'sns lib NAME --wrap --out FILE.yaml' only", "no --out, or one of those")
    if args.name is None:
        if args.wrap:
            raise SNSError.at(Loc("--wrap"), "--wrap needs a template name", "sns lib NAME --wrap")
        return _list(directory)
    if args.wrap:
        from .testing import wrapper_yaml

        cat = catalogue(directory)
        if args.name not in cat:
            return _show(directory, args.name)  # raises with a suggestion
        text = wrapper_yaml(cat[args.name][0], args.name)
        if args.out:
            if Path(args.out).suffix.lower() not in (".yaml", ".yml"):
                raise SNSError.at(Loc("--out"), f"--out {args.out!r}: a network file is written as YAML",
                                  "a .yaml file")
            fileio.atomic_write_text(args.out, text, "--out")
            print(f"wrote {args.out} (a network instantiating {args.name})")
        else:
            print(text, end="")
        return 0
    return _show(directory, args.name)


def register(sub: Any) -> None:
    """Add the ``lib`` subcommand to the ``sns`` parser.

    Args:
        sub: the subparsers object of ``sns`` (``parser.add_subparsers()``).
    """
    c = sub.add_parser("lib", help="list the functional-subnetwork library; 'sns lib figures --out DIR'")
    c.add_argument("name", nargs="?", help="a template name, or 'figures'")
    c.add_argument("--dir", help="library directory (default: networks/lib)")
    c.add_argument("--out", help="with 'figures': output directory (created if missing); with --wrap: "
                   "the network file to write (default: printed)")
    c.add_argument("--wrap", action="store_true", help="print a network file instantiating the template")
    c.set_defaults(func=cmd_lib)


# ---------------------------------------------------------------------------------------------
# figures


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figures(directory: Path, out: Path) -> int:
    """Draw a diagram of every template (``diagram_<name>.svg``) and the plots of
    docs/library.md into ``out`` (created if missing), printing each number measured next to its
    prediction; see :func:`measure_figures`.

    Returns:
        The exit status, 0.
    """
    measure_figures(directory, out)
    return 0


def measure_figures(directory: Path, out: Path) -> dict[str, Any]:
    """Write the figures of :func:`figures` and return the numbers measured on the way.

    Keys: ``half_center_period_s`` {delta (mV): period (s), NaN when locked}, ``latch_mV``
    {"right": U after the pulse into right, "left": ...}, ``course_period_s`` {speed current (nA):
    period (s), NaN when locked}, ``pi_error_pct`` {case label: [error per step (% of range)]},
    ``integrator_rate`` (mV/ms), ``differentiator_peak`` (time after the step in ms, value in mV).
    The printed lines show the same numbers next to the references (table, AnimatLab, rule).
    """
    from .drawing import draw
    from .elaborate import elaborate
    from .testing import wrapper_yaml

    fileio.output_directory(out, "--out")
    cat = catalogue(directory)
    with tempfile.TemporaryDirectory() as tmp:
        for name, (path, _tpl) in cat.items():
            wrap = Path(tmp) / f"{name}.yaml"
            fileio.atomic_write_text(wrap, wrapper_yaml(path, name))
            how = draw(elaborate(wrap), out / f"diagram_{name}.svg")
            print(f"wrote {out / f'diagram_{name}.svg'} ({how})")
    measured: dict[str, Any] = {}
    measured.update(_fig_cpg(directory, out))
    measured.update(_fig_pi(directory, out))
    measured.update(_fig_integrator_differentiator(directory, out))
    return measured


def _fig_cpg(directory: Path, out: Path) -> dict[str, Any]:
    from .rules import cpg_g_syn, nap_rest_at_R
    from .testing import Harness

    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(10, 9))
    table = [(-1.0, None), (0.01, 1.62), (0.1, 1.11), (1.0, 0.62)]
    g_na = nap_rest_at_R(R=20, G_m=1, S_m=0.05, E_m=20, S_h=-0.05, E_h=0, dE_Na=110)
    print("half-centre CPG (docs/equations.md §1.5b): delta, g_syn rule, period measured vs table")
    hc_periods: dict[float, float] = {}
    for delta, period in table:
        h = Harness.template(directory / "cpg.yaml", "half_center", params={"delta": f"{delta} mV"})
        res = h.run("20 s", record=["left", "right"], record_every=10)
        per = res.period("left", between=(4000, None))
        hc_periods[delta] = per / 1000
        g = cpg_g_syn(
            delta=delta, G_m=1, G_Na=g_na, S_m=0.05, E_m=20, S_h=-0.05, E_h=0, dE_Na=110, dE_syn=-40
        )
        got = "locked" if math.isnan(per) else f"{per / 1000:.3f} s"
        want = "locked" if period is None else f"{period:.2f} s"
        print(f"  delta = {delta:+5.2f} mV  g_syn = {g:.4f} uS  period {got:>8} (table {want})")
        if delta == 0.1:
            axes[0].plot(res.t / 1000, res.u("left"), label="left")
            axes[0].plot(res.t / 1000, res.u("right"), label="right")
            axes[0].set_title(f"half-centre, delta = 0.1 mV: period {got} (table {want})")
            axes[0].set_xlim(0, 8)
            axes[0].legend(loc="upper right")
    # latch flipped both ways
    h = Harness.template(directory / "cpg.yaml", "half_center", params={"delta": "-1 mV"})
    res = h.run(
        "4 s",
        drive={"right": ("pulse", "10 nA", "1000 ms", "5 ms"), "left": ("pulse", "10 nA", "2500 ms", "5 ms")},
        record=["left", "right"],
    )
    axes[1].plot(res.t / 1000, res.u("left"), label="left")
    axes[1].plot(res.t / 1000, res.u("right"), label="right")
    axes[1].set_title("latch, delta = -1 mV: 5 ms, 10 nA pulses at 1.0 s (right) and 2.5 s (left)")
    axes[1].legend(loc="upper right")
    latch = {"right": res.value_at("right", 2400), "left": res.value_at("left", 3900)}
    print(
        "  latch delta = -1 mV: after pulse into right at 1 s, right = "
        f"{latch['right']:.2f} mV; after pulse into left at 2.5 s, left = "
        f"{latch['left']:.2f} mV (R = 20)"
    )
    print("course CPG (AnimatLab, docs/equations.md §1.5d): speed current, period measured vs AnimatLab")
    h = Harness.template(directory / "course_cpg.yaml", "course_cpg")
    course: dict[float, float] = {}
    for current, period in [(0, None), (2, None), (4, 1.73), (8, 1.35), (12, 1.17), (20, 0.96)]:
        res = h.run("25 s", drive={"speed": ("constant", current)}, record=["hc1", "hc2"], record_every=10)
        per = res.period("hc1", between=(8000, None))
        course[float(current)] = per / 1000
        got = "locked" if math.isnan(per) else f"{per / 1000:.3f} s"
        want = "locked" if period is None else f"{period:.2f} s"
        err = "" if period is None or math.isnan(per) else f"  ({100 * (per / 1000 / period - 1):+.1f} %)"
        print(f"  {current:>2} nA  period {got:>8} (AnimatLab {want}){err}")
        if current in (4, 20):
            axes[2].plot(res.t / 1000, res.u("hc1"), label=f"hc1, {current} nA: {got}")
    axes[2].set_xlim(0, 10)
    axes[2].set_title("course CPG against descending drive")
    axes[2].legend(loc="upper right")
    for ax in axes:
        ax.set_ylabel("U (mV)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fileio.save_figure(fig, out / "cpg_traces.png", dpi=100)
    plt.close(fig)
    print(f"wrote {out / 'cpg_traces.png'}")
    return {"half_center_period_s": hc_periods, "latch_mV": latch, "course_period_s": course}


def _fig_pi(directory: Path, out: Path) -> dict[str, Any]:
    import numpy as np

    from .rules import angle_to_current
    from .testing import FirstOrderJoint, Harness

    plt = _plt()
    A, _B = angle_to_current(theta_min=0.5, theta_max=2.5, R=20)
    steps = [(2.0, 0, 1500), (1.0, 1500, 3000), (2.3, 3000, 4500), (1.2, 4500, 6000)]
    cmd = [("step", A * th, t0, t1) for th, t0, t1 in steps]
    cases = [
        ("P only (g_int = 0)", "0 uS"),
        ("PI (g_int = 10 nS)", "0.01 uS"),
        ("PI, g_int = 0.5 uS", "0.5 uS"),
    ]
    fig, axes = plt.subplots(len(cases), 2, figsize=(12, 9), sharex=True)
    print("PI joint controller on a first-order joint (range 0.5-2.5 rad): steady-state error per step")
    pi_errors: dict[str, list[float]] = {}
    for row, (label, g_int) in enumerate(cases):
        h = Harness.template(directory / "pi_controller.yaml", "pi_controller", params={"g_int": g_int})
        res = h.run("6 s", drive={"cp": cmd}, plant=FirstOrderJoint(A=A), record_every=10)
        th = res.trace("theta")
        t = res.log_t / 1000
        ref = np.zeros_like(t)
        for v, t0, t1 in steps:
            ref[(res.log_t >= t0) & (res.log_t < t1)] = v
        errs = []
        for v, _t0, t1 in steps:
            errs.append(abs(v - res.steady("theta", between=(t1 - 300, t1))) / 2.0 * 100)
        pi_errors[label] = errs
        print(f"  {label:<22} errors: " + ", ".join(f"{e:.2f} %" for e in errs) + " of range")
        axes[row, 0].plot(t, ref, "k--", lw=1, label="commanded")
        axes[row, 0].plot(t, th, label="joint angle")
        axes[row, 0].set_ylabel("theta (rad)")
        axes[row, 0].set_title(label)
        axes[row, 0].legend(loc="upper right", fontsize=8)
        for n in ("int.u1", "int.u2", "int_pos", "int_neg"):
            axes[row, 1].plot(res.t / 1000, res.u(n), label=n)
        axes[row, 1].axhline(20, color="gray", lw=0.5)
        axes[row, 1].axhline(0, color="gray", lw=0.5)
        axes[row, 1].set_ylabel("U (mV)")
        axes[row, 1].set_title("integrator sides and integral neurons")
        axes[row, 1].legend(loc="upper right", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.tight_layout()
    fileio.save_figure(fig, out / "pi_step_responses.png", dpi=100)
    plt.close(fig)
    print(f"wrote {out / 'pi_step_responses.png'}")
    return {"pi_error_pct": pi_errors}


def _fig_integrator_differentiator(directory: Path, out: Path) -> dict[str, Any]:
    import numpy as np

    from .rules import differentiator_peak_time, integrator_rate
    from .testing import Harness

    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    h = Harness.template(directory / "integrator.yaml", "integrator")
    res = h.run(
        "700 ms", drive={"inc": ("step", 0.5, "50 ms", "150 ms"), "reset": ("pulse", 20, "300 ms", "20 ms")}
    )
    d = res.u("pos") - res.u("neg")
    w = (res.t > 60) & (res.t < 140)
    slope = np.polyfit(res.t[w], d[w], 1)[0]
    print(f"integrator: dD/dt = {slope:.4f} mV/ms (I/C = {integrator_rate(I=0.5, C=5):.4f})")
    axes[0].plot(res.t, res.u("pos"), label="U1")
    axes[0].plot(res.t, res.u("neg"), label="U2")
    axes[0].plot(res.t, d, label="D = U1 - U2")
    axes[0].set_title("integrator: 0.5 nA for 100 ms, hold, reset at 300 ms")
    axes[0].legend()
    h = Harness.template(directory / "differentiator.yaml", "differentiator")
    res = h.run("600 ms", drive={"in": ("step", "20 nA", "100 ms")})
    v, tp = res.peak("out")
    ts = differentiator_peak_time(tau_fast=5, tau_slow=205)
    print(f"differentiator: step-response peak at {tp - 100:.2f} ms (t* = {ts:.2f} ms), {v:.2f} mV")
    for n in ("fast", "slow", "out"):
        axes[1].plot(res.t, res.u(n), label=n)
    axes[1].set_title("differentiator step response (tau_f 5 ms, tau_s 205 ms, k 0.5)")
    axes[1].legend()
    for ax in axes:
        ax.set_xlabel("time (ms)")
        ax.set_ylabel("U (mV)")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fileio.save_figure(fig, out / "integrator_differentiator.png", dpi=100)
    plt.close(fig)
    print(f"wrote {out / 'integrator_differentiator.png'}")
    return {"integrator_rate": float(slope), "differentiator_peak": (float(tp - 100), float(v))}
