"""``sns sweep``: run a network over a set of parameter values and tabulate named measures.

    sns sweep networks/examples/half_center.yaml --param delta=0.01:1:log20 \\
        --param drive=0:2:lin5 --stim 'kick:constant:value={drive}' \\
        --measure 'period(hc.left)' --duration 5s --out results.csv --plot period.png

A swept name is a top-level parameter of the network (each variant is elaborated with its value;
plain numbers take the canonical unit of the parameter's default, e.g. mV) or a ``{name}``
placeholder in a ``--stim`` template. See docs/sweeps.md.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path
from typing import Any

from ..errors import Loc, SNSError, did_you_mean

_PLACEHOLDER = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)\}")
_NEURON_ARGS = {"phase": 2}  # measures whose first N arguments are neuron names (default 1)


def register(sub: Any) -> None:
    """Add the ``sweep`` subcommand to the ``sns`` parser."""
    c = sub.add_parser(
        "sweep",
        help="run a network over parameter values and tabulate measures",
        epilog="exit codes: 0 done (failed variants are rows with status 'failed'); 2 bad input "
        "(--param:1:COL messages); 130 interrupted (SIGINT or SIGTERM): the finished rows are kept, "
        "rerun with --resume. See docs/sweeps.md.",
    )
    c.add_argument("network", help="network YAML file")
    c.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="NAME=SPEC",
        help="swept parameter: a,b,c | lo:hi:linN | lo:hi:logN | lo:hi:stepX | lo:hi[:log] "
        "(bounds for --sample); units allowed (0.01:1 mV:log20)",
    )
    c.add_argument(
        "--set", action="append", metavar="NAME=VALUE", help="fix a network parameter for the sweep"
    )
    c.add_argument(
        "--combine",
        choices=("grid", "zip"),
        default="grid",
        help="every combination (grid, default) or the i-th value of each (zip)",
    )
    c.add_argument("--sample", metavar="random:N|sobol:N", help="draw N points over the lo:hi bounds")
    c.add_argument("--seed", type=int, default=0, help="seed of --sample (default 0)")
    c.add_argument(
        "--stim",
        action="append",
        metavar="INPUT:KIND:k=v,...",
        help="stimulus for every variant; {name} is replaced by a swept value",
    )
    c.add_argument(
        "--measure",
        action="append",
        required=True,
        metavar="[LABEL=]NAME(args)",
        help="period(NEURON), steady(NEURON), rise_time(NEURON), phase(A,B), speed, tripod_phase, "
        "module:function ... (repeatable)",
    )
    c.add_argument("--duration", help="simulated time per variant (default: the file's simulation.duration)")
    c.add_argument("--dt", help="neural time step (default: the file's, else 0.1 ms)")
    c.add_argument(
        "--record", action="append", metavar="GLOB", help="neurons to record (measured ones are added)"
    )
    c.add_argument("--record-every", type=int, default=1, help="record every N steps (default 1)")
    c.add_argument("--body", help="body mapping YAML: closed-loop variants (one per task)")
    c.add_argument("--out", required=True, help="results table: .csv or .parquet")
    c.add_argument("--plot", help="also plot the first measure (or --plot-measure) against the parameters")
    c.add_argument("--plot-measure", help="column to plot (default: the first measure)")
    c.add_argument("--resume", action="store_true", help="keep the rows already in --out and run the rest")
    c.add_argument("--retry-failed", action="store_true", help="with --resume: run failed rows again")
    c.add_argument("--force", action="store_true", help="overwrite an existing --out")
    c.add_argument("--workers", type=int, default=1, help="processes (default 1: this one)")
    c.add_argument("--scheduler", help="tcp://host:port of a running Dask scheduler")
    c.add_argument(
        "--batch", type=int, default=64, help="open-loop variants per batched kernel call (default 64)"
    )
    c.add_argument(
        "--allow-outside",
        action="store_true",
        help="allow imports and data files outside the network's directory tree and networks/lib",
    )
    c.set_defaults(func=cmd_sweep)


def _time(text: str, flag: str) -> float:
    from ..cli import _quantity

    v = _quantity(text, "time", flag)
    if not v > 0:
        raise SNSError.at(Loc(flag), f"{flag} {text!r} is not positive", "a time > 0")
    return v


def _classify(axes: list[Any], defaults: dict[str, str], templates: list[str]) -> list[str]:
    """Names of the axes that are network parameters; the others must be --stim placeholders."""
    from ..units import canonical_unit, parse_quantity
    from .spec import _err

    used = {m.group(1) for t in templates for m in _PLACEHOLDER.finditer(t)}
    net_params = []
    for a in axes:
        if a.name in defaults:
            if a.name in used:
                raise _err(
                    1, f"'{a.name}' is both a network parameter and a --stim placeholder", "one meaning"
                )
            try:
                dim = tuple(parse_quantity(defaults[a.name]).dim)
            except Exception:  # noqa: BLE001 - an expression default: values pass as given
                dim = None
            if dim is not None and any(dim):
                unit = canonical_unit(dim)
                if a.unit == "":
                    a.unit = unit  # plain numbers in the parameter's canonical unit
                elif a.unit != unit:
                    raise _err(
                        len(a.name) + 2,
                        f"'{a.name}' is {unit!r}-valued like its default "
                        f"{defaults[a.name]!r}, the values are in {a.unit!r}",
                        f"values in {unit}",
                    )
            net_params.append(a.name)
        elif a.name not in used:
            raise _err(
                1,
                f"'{a.name}' is neither a parameter of the network nor a --stim placeholder"
                f"{did_you_mean(a.name, list(defaults))}",
                "one of: "
                + (", ".join(k for k in defaults if "." not in k) or "(the file has no params)")
                + f", an instance's INSTANCE.NAME, or {{{a.name}}} in a --stim template",
            )
    swept = {a.name for a in axes}
    for k, t in enumerate(templates):
        for m in _PLACEHOLDER.finditer(t):
            if m.group(1) not in swept:
                raise SNSError.at(
                    Loc("--stim", 1, m.start() + 1),
                    f"placeholder {{{m.group(1)}}} is not a swept parameter",
                    "a name given with --param" + (f" (stimulus {k + 1})" if len(templates) > 1 else ""),
                )
    return net_params


def _check_measures(measures: list[Any], net: Any, closed: bool) -> list[str]:
    """Check the neuron names of built-in measures; returns them (to be recorded)."""
    names = []
    for m in measures:
        if m.closed_loop is None:
            continue
        if m.closed_loop and not closed:
            raise SNSError.at(
                Loc("--measure", 1, 1),
                f"'{m.text}' measures a walk",
                "--body MAPPING for a closed-loop sweep, or an open-loop measure",
            )
        if not m.closed_loop and closed:
            raise SNSError.at(
                Loc("--measure", 1, 1),
                f"'{m.text}' measures neuron traces, which a closed-loop sweep does not record",
                "speed, tripod_phase, distance, duty, ... or module:function",
            )
        if m.closed_loop:
            continue
        want = _NEURON_ARGS.get(m.name, 1)
        if len(m.args) < want or not all(isinstance(a, str) for a in m.args[:want]):
            raise SNSError.at(
                Loc("--measure", 1, 1),
                f"'{m.text}' needs {want} neuron name(s)",
                f"e.g. {m.name}(hc.left" + (", hc.right)" if want == 2 else ")"),
            )
        for a in m.args[:want]:
            try:
                net.neuron_index(a)
            except SNSError as exc:
                col = m.text.find(a) + 1
                raise SNSError.at(
                    Loc("--measure", 1, max(col, 1)), exc.diagnostics[0].message, exc.diagnostics[0].expected
                ) from None
            names.append(a)
    return names


def cmd_sweep(args: argparse.Namespace) -> int:
    """Parse and check everything, run the sweep, write the table (and plot); exit code."""
    import glob

    from .. import compile_file
    from ..cli import _params
    from ..elaborate import elaborate
    from ..fileio import check_output
    from .measures import parse_measure
    from .plot import plot_sweep
    from .runner import SweepJob, run_sweep, stimuli_of
    from .spec import combine, parse_param, parse_sample
    from .table import table_format

    table_format(args.out, "--out")
    check_output(args.out, "--out")
    if args.plot:
        from ..fileio import figure_format

        figure_format(args.plot, "--plot")
        check_output(args.plot, "--plot")
    if Path(args.out).exists() and not (args.resume or args.force):
        raise SNSError.at(
            Loc("--out"),
            f"--out {args.out!r} exists",
            "--resume to continue that sweep, --force to overwrite it, or another --out",
        )
    if args.workers < 1:
        raise SNSError.at(Loc("--workers"), f"--workers {args.workers}", "an integer >= 1")
    if args.batch < 1:
        raise SNSError.at(Loc("--batch"), f"--batch {args.batch}", "an integer >= 1")
    if args.record_every < 1:
        raise SNSError.at(Loc("--record-every"), f"--record-every {args.record_every}", "an integer >= 1")
    if args.scheduler is not None and not re.match(
        r"^(tcp|tls|inproc|ucx)://[^\s:]+(:\d+)?$", args.scheduler
    ):
        raise SNSError.at(
            Loc("--scheduler"), f"--scheduler {args.scheduler!r}", "an address like tcp://127.0.0.1:8786"
        )
    axes = [parse_param(p) for p in args.param]
    sample = parse_sample(args.sample)
    measures = [parse_measure(m) for m in args.measure]
    labels = [m.label for m in measures]
    if len(set(labels)) < len(labels):
        raise SNSError.at(
            Loc("--measure"), "two measures have the same label", "distinct labels (LABEL=NAME(args))"
        )
    fixed = _params(args.set)
    compiled = str(args.network).endswith(".snsc")
    if compiled and fixed:
        raise SNSError.at(
            Loc("--set"), "a compiled .snsc keeps no parameters to set", "the network's YAML file"
        )
    net = compile_file(args.network, fixed)
    prov = getattr(net, "provenance", None)
    defaults: dict[str, str] = {}
    file_duration = net.meta.get("duration")
    if not compiled:  # a .snsc keeps no parameters: only --stim placeholders can be swept
        g = prov.graph if prov is not None and prov.graph is not None else elaborate(args.network, fixed)
        defaults = dict(g.params)
        file_duration = g.duration
        for inst, values in (prov.instance_params if prov is not None else {}).items():
            defaults.update({f"{inst}.{k}": v for k, v in values.items() if inst})
    templates = list(args.stim or [])
    if compiled:
        used = {m.group(1) for t in templates for m in _PLACEHOLDER.finditer(t)}
        for a in axes:
            if a.name not in used:
                raise SNSError.at(
                    Loc("--param", 1, 1),
                    f"'{a.name}': a compiled .snsc keeps no parameters (only --stim placeholders "
                    "can be swept)",
                    f"the network's YAML file, or {{{a.name}}} in a --stim template",
                )
    net_params = _classify(axes, defaults, templates)
    variants = combine(axes, args.combine, sample, args.seed)
    duration = _time(args.duration, "--duration") if args.duration else file_duration
    if not duration:
        raise SNSError.at(
            Loc("--duration"), "no --duration and the file has no simulation.duration", "--duration 5s"
        )
    dt = _time(args.dt, "--dt") if args.dt else None
    measured = _check_measures(measures, net, args.body is not None)
    record = None
    if not args.body:
        base = list(args.record or net.meta.get("record") or [])
        named = [glob.escape(n) for n in measured]
        if base:
            record = base + named
        elif named and all(m.closed_loop is not None for m in measures):
            record = named  # only what the built-in measures read (a user function may read any)
    units = {a.name: a.unit for a in axes}
    job = SweepJob(
        str(args.network),
        list(args.measure),
        duration,
        units,
        net_params,
        templates,
        fixed,
        dt,
        record,
        args.record_every,
        args.body,
        bool(args.allow_outside),
        args.batch,
        dict(net.meta.get("sources", {})),
    )
    if args.body:
        from ..body.mapping import load_mapping

        load_mapping(args.body)  # a bad mapping: its own message, before anything runs
        if args.dt:
            raise SNSError.at(
                Loc("--dt"),
                "--dt applies to open-loop sweeps",
                "no --dt with --body (the mapping sets the steps)",
            )
    if variants:
        stimuli_of(job, net, variants[0])  # --stim templates checked once, at their flag
        if record:
            from ..simulator import Simulator

            Simulator(net, dt).record_indices(record)
    params = [a.name for a in axes]
    for a in axes:
        if a.name in net_params and a.unit:
            print(f"{a.name}: {len(a.values) or 'sampled'} values in {a.unit}", file=sys.stderr)
    t0 = time.perf_counter()
    c0 = time.process_time()
    rows, complete = run_sweep(
        job,
        variants,
        args.out,
        params,
        args.resume,
        args.retry_failed,
        args.workers,
        args.scheduler,
        progress=True,
        log=lambda s: print(s, file=sys.stderr),
    )
    wall = time.perf_counter() - t0
    ok = sum(r["status"] == "ok" for r in rows)
    where = (
        "local"
        if args.workers == 1 and not args.scheduler
        else (f"dask {args.scheduler}" if args.scheduler else f"{args.workers} processes")
    )
    print(
        f"wrote {args.out}: {len(rows)} of {len(variants)} variants ({ok} ok, {len(rows) - ok} failed) in "
        f"{wall:.2f} s wall, {time.process_time() - c0:.2f} s CPU in this process ({where}"
        f"{', open loop, batched kernel' if not args.body else ', closed loop'})"
        + ("" if complete else "; interrupted: the finished rows are kept, rerun with --resume")
    )
    failed = [r for r in rows if r["status"] != "ok"]
    for r in failed[:3]:
        print(f"  variant {r['variant']} failed: {r['error']}", file=sys.stderr)
    if args.plot and rows:
        from .table import TAIL, columns

        measure_cols = [c for c in columns(params, rows) if c not in (*TAIL, "variant", *params)]
        first = measures[0].label
        col = args.plot_measure or next((c for c in measure_cols if c == first or c.startswith(first)), None)
        if args.plot_measure and not any(args.plot_measure in r for r in rows):
            raise SNSError.at(
                Loc("--plot-measure"),
                f"no column '{args.plot_measure}'",
                "one of: " + ", ".join(c for c in rows[0] if c not in params),
            )
        if col is not None:
            logs = {a.name for a in axes if a.text.strip().split(":")[-1].startswith("log") or a.log}
            from .measures import UNITS

            m_unit = next((UNITS.get(m.name, "") for m in measures if col.startswith(m.label)), "")
            n = plot_sweep(
                rows,
                params,
                col,
                args.plot,
                units,
                logs,
                f"{Path(args.network).name}: {col}",
                measure_unit=m_unit,
            )
            print(f"wrote {args.plot} ({n} points of '{col}')")
    return 0 if complete else 130
