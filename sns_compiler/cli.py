"""The ``sns`` command line. Bad input: one message per problem, exit code 2, no traceback."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from pathlib import Path
from typing import Any

from .errors import Diagnostic, Loc, SNSError, escape_controls

EXIT_INPUT = 2
"""Exit status of every input error: a bad file, flag or value (one message per problem)."""
EXIT_NONFINITE = 3
"""Exit status of ``sns run`` when the state became NaN or infinite (the recording up to the step
before is saved); with ``--body`` also when the run was stopped as failed."""
EXIT_INTERRUPTED = 130
"""Exit status after SIGINT or SIGTERM; the partial recording is saved."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own errors: usage + message, exit 2
        self.print_usage(sys.stderr)
        sys.stderr.write(f"sns: error: {escape_controls(message)}\n")
        raise SystemExit(EXIT_INPUT)


from .cliargs import parse_params as _params  # noqa: E402 - kept as names for old callers
from .cliargs import parse_quantity as _quantity  # noqa: E402


def _is_mapping_file(path: str) -> bool:
    """A body mapping file has a top-level 'body' key and no 'version'."""
    from .yamlio import load_yaml

    try:
        data, _ = load_yaml(path)
    except SNSError:
        return False
    return isinstance(data, dict) and "body" in data and "version" not in data


def _validate_mapping(path: str, network: Any | None) -> str:
    from .body.mapping import load_mapping
    from .errors import Diagnostic, did_you_mean

    mapping = load_mapping(path)
    text = (
        f"{path}: ok ({len(mapping.joints)} actuated joints, {len(mapping.muscles)} muscles, "
        f"{len(mapping.sensors)} sensors, {len(mapping.feet)} feet)"
    )
    if network is not None:
        names = set(network.names)
        missing = [
            Diagnostic(
                loc,
                f"neuron '{n}' is not in the network{did_you_mean(n, network.names)}",
                "a neuron name of the network",
            )
            for n, loc in mapping.neuron_locs.items()
            if n not in names
        ]
        if missing:
            raise SNSError(missing)
        text += f"; all {len(mapping.neuron_locs)} neuron names bind to the network"
    return text


def cmd_validate(args: argparse.Namespace) -> int:
    """``sns validate``: load, check and elaborate a network file and its imports, or check a
    body mapping file alone, and print a one-line summary of each.

    With ``--body`` the mapping (a path, or the name of a shipped body such as ``simroach2``) is
    checked too, and every neuron name it uses must be a neuron of the network.

    Args:
        args: the parsed command line (``network``, ``param``, ``body``).

    Returns:
        The exit status, 0 (a problem is raised, not returned).

    Raises:
        SNSError: any problem in the files (at its file, line and column), a mapping neuron that
            is not in the network, or ``--param`` given with a mapping file alone.
    """
    from .elaborate import elaborate

    if args.body is None and _is_mapping_file(args.network):
        if args.param:
            raise SNSError.at(Loc("--param"), "--param applies to a network file, not to a body mapping",
                              "no --param, or a network file (with --body MAPPING to check both)")
        print(_validate_mapping(args.network, None))
        return 0
    body = None
    if args.body:
        from .resources import resolve_body

        body = str(resolve_body(args.body, "--body"))
    g = elaborate(args.network, _params(args.param))
    print(
        f"{args.network}: ok ({g.n_neurons} neurons, {g.n_synapses} synapses, {len(g.instances)} instances)"
    )
    if body:
        print(_validate_mapping(body, g))
    return 0


def cmd_inspect(args: argparse.Namespace) -> int:
    """``sns inspect``: print what an elaborated network holds.

    The summary counts neurons (with persistent sodium), synapses, neuron and synapse types, the
    instance tree with each instance's template and ports, and the input channels (scale in nA).
    ``--neurons`` adds one line per neuron (C in nF, G_m in µS, E_r in mV, I_bias in nA, R in mV,
    G_Na in µS where present), ``--synapses`` one per synapse (g_max in µS, E_syn, E_lo, E_hi in
    mV). ``--json`` prints the same as one JSON object, with the lists asked for as
    ``neuron_list`` and ``synapse_list`` (the keys name their units, e.g. ``C_nF``).

    Args:
        args: the parsed command line (``network``, ``param``, ``neurons``, ``synapses``, ``json``).

    Returns:
        The exit status, 0.

    Raises:
        SNSError: a problem in the network file or its imports.
    """
    from .elaborate import elaborate

    g = elaborate(args.network, _params(args.param))
    s = g.summary()
    if args.json:
        s["instances_tree"] = {
            p: {
                "template": i.template,
                "ports": {k: v[0] for k, v in i.ports.items()},
                "neurons": i.stop - i.first,
            }
            for p, i in g.instances.items()
        }
        if args.neurons:
            nb = g.neurons
            s["neuron_list"] = [
                {"name": n, "type": g.neuron_type[i], "C_nF": float(nb["C"][i]),
                 "G_m_uS": float(nb["G_m"][i]), "E_r_mV": float(nb["E_r"][i]),
                 "I_bias_nA": float(nb["I_bias"][i]), "R_mV": float(nb["R"][i]),
                 **({"G_Na_uS": float(g.nap["G_Na"][i])} if g.has_nap[i] else {})}
                for i, n in enumerate(g.names)
            ]
        if args.synapses:
            s["synapse_list"] = [
                {"pre": g.names[g.pre[k]], "post": g.names[g.post[k]],
                 "type": g.syn_type_names[g.syn_type[k]], "g_max_uS": float(g.syn["g_max"][k]),
                 "E_syn_mV": float(g.syn["E_syn"][k]), "E_lo_mV": float(g.syn["E_lo"][k]),
                 "E_hi_mV": float(g.syn["E_hi"][k])}
                for k in range(g.n_synapses)
            ]
        print(json.dumps(s, indent=2))
        return 0
    print(f"network {args.network}")
    print(f"  neurons   {s['neurons']} ({s['nap_neurons']} with persistent sodium)")
    print(f"  synapses  {s['synapses']}")
    for t, c in sorted(s["neuron_types"].items()):
        print(f"    neuron type  {t:<24} {c}")
    for t, c in sorted(s["synapse_types"].items()):
        print(f"    synapse type {t:<24} {c}")
    if g.instances:
        print(f"  instances {len(g.instances)}")
        for p, inf in sorted(g.instances.items()):
            depth = p.count(".")
            ports = ", ".join(f"{k}({v[0]})" for k, v in inf.ports.items())
            print(
                f"    {'  ' * depth}{p.rsplit('.', 1)[-1]:<16} : {inf.template:<18} "
                f"{inf.stop - inf.first:>5} neurons  ports: {ports or '-'}"
            )
    if g.inputs:
        print("  inputs")
        for k, ch in g.inputs.items():
            print(f"    {k:<16} -> {len(ch.targets)} neurons, scale {ch.scale:g} nA")
    if args.neurons:
        print("  neuron list (C nF, G_m µS, E_r mV, I_bias nA, R mV)")
        nb = g.neurons
        for i, n in enumerate(g.names):
            extra = f"  NaP G_Na={g.nap['G_Na'][i]:.4g} µS" if g.has_nap[i] else ""
            print(
                f"    {n:<40} {nb['C'][i]:8.4g} {nb['G_m'][i]:8.4g} {nb['E_r'][i]:8.4g} "
                f"{nb['I_bias'][i]:8.4g} {nb['R'][i]:6.4g}{extra}"
            )
    if args.synapses:
        print("  synapse list (g_max µS, E_syn mV, E_lo mV, E_hi mV)")
        for k in range(g.n_synapses):
            print(
                f"    {g.names[g.pre[k]]} -> {g.names[g.post[k]]}  [{g.syn_type_names[g.syn_type[k]]}] "
                f"{g.syn['g_max'][k]:.4g} {g.syn['E_syn'][k]:.4g} {g.syn['E_lo'][k]:.4g} "
                f"{g.syn['E_hi'][k]:.4g}"
            )
    return 0


def cmd_graph(args: argparse.Namespace) -> int:
    """``sns graph``: draw the network to ``--out`` (.svg, .png, .pdf or .dot).

    The ``authoring`` view clusters neurons by instance (nested boxes), the ``flat`` view draws
    the neurons and synapses without them; Graphviz's ``dot`` is used when it is on the PATH,
    else a built-in layout (docs/cli.md).

    Args:
        args: the parsed command line (``network``, ``param``, ``out``, ``view``).

    Returns:
        The exit status, 0.

    Raises:
        SNSError: an output path that cannot be written (checked before the network is
            loaded), a problem in the network file, or an extension other than .svg, .png, .pdf
            or .dot.
    """
    from .drawing import draw
    from .elaborate import elaborate
    from .fileio import check_output

    check_output(args.out, "--out")
    g = elaborate(args.network, _params(args.param))
    how = draw(g, args.out, args.view, "--out")
    print(f"wrote {args.out} ({args.view} view, {how})")
    return 0


def cmd_compile(args: argparse.Namespace) -> int:
    """``sns compile``: compile a network to a ``.snsc`` file of kernel arrays, written atomically.

    ``--compact`` stores synaptic weights as float32 (12 bytes a synapse), which pays for
    networks far larger than the processor's cache. The file is read back by ``sns run`` and
    :meth:`sns_compiler.compiler.CompiledNetwork.load`; parameters are fixed at this point.

    Args:
        args: the parsed command line (``network``, ``param``, ``output``, ``compact``).

    Returns:
        The exit status, 0.

    Raises:
        SNSError: an output path that cannot be written, or a problem in the network file.
    """
    from .compiler import compile_graph
    from .elaborate import elaborate
    from .fileio import check_output

    check_output(args.output, "--output")
    t0 = time.perf_counter()
    net = compile_graph(elaborate(args.network, _params(args.param)), compact=args.compact)
    net.save(args.output, "--output")
    print(
        f"wrote {args.output}: {net.n_neurons} neurons, {net.n_synapses} synapses, "
        f"{net.cls_pre.shape[0]} activation classes ({time.perf_counter() - t0:.2f} s)"
    )
    return 0


def _positive_time(text: str, flag: str, what: str) -> float:
    value = _quantity(text, "time", flag)
    if not value > 0:
        raise SNSError.at(Loc(flag), f"{flag} {text!r} is not positive", f"{what} > 0")
    return value


def check_samples(duration: float, dt: float, args: argparse.Namespace) -> None:
    """Refuse a run shorter than one time step, which would record only its initial state.

    Args:
        duration: the simulated time (ms).
        dt: the neural time step (ms).
        args: the parsed command line; ``args.dt`` tells whether ``--dt`` was given.

    Raises:
        SNSError: at ``--dt`` when it was given, else at ``--duration``, if ``duration / dt``
            rounds to less than one step.
    """
    if round(duration / dt) >= 1:
        return
    given_dt = getattr(args, "dt", None)
    flag = "--dt" if given_dt else "--duration"
    raise SNSError.at(
        Loc(flag),
        f"the time step {dt:g} ms is longer than the run ({duration:g} ms): it would hold no step, "
        "only its initial sample",
        "a duration of at least one time step" if flag == "--duration" else "a time step no longer than "
        "the duration",
    )


def run_out(args: argparse.Namespace) -> str:
    """--out, or the default ``<network name>.npz`` in the current directory."""
    return args.out if args.out is not None else Path(args.network).stem + ".npz"


def cmd_run(args: argparse.Namespace) -> int:
    """``sns run``: simulate a network open loop, or closed loop on a body with ``--body``.

    Every flag is checked before anything is compiled or run: ``--duration`` and ``--dt`` must be
    positive times (quantities such as ``5s`` or ``0.1ms``, converted to ms), the ``--out``
    extension must name a recording format (.npz or .csv, docs/recording.md), ``--record-every``
    (neural steps) and ``--threads`` must be at least 1, the video flags need ``--body`` (and all
    but ``--video`` itself need ``--video``), and ``--param`` does not apply to a ``.snsc``.
    Without ``--duration`` the file's ``simulation.duration`` is used; without ``--out`` the
    recording goes to ``<network name>.npz`` in the current directory. With ``--body`` the run is
    handed to :func:`sns_compiler.body.closed_loop.run_closed_loop_cli`. A progress bar is shown
    on a terminal for runs of 2 s simulated or longer.

    Args:
        args: the parsed command line of ``sns run``.

    Returns:
        The exit status: 0 when the run completed; :data:`EXIT_NONFINITE` (3) when the state
        became NaN or infinite (or, with ``--body``, the run was stopped as failed);
        :data:`EXIT_INTERRUPTED` (130) after SIGINT or SIGTERM. The recording up to the stop is
        saved in every case.

    Raises:
        SNSError: a bad flag (reported at that flag), a network file without
            ``simulation.duration`` and no ``--duration``, a ``--record`` pattern that matches
            no neuron, or a problem in the network file.
    """
    from . import compile_file
    from .fileio import check_output
    from .names import split_patterns
    from .recording import output_format
    from .simulator import Simulator
    from .stimuli import parse_cli_stimulus

    # every flag is checked before the network is compiled and the run starts
    duration = _positive_time(args.duration, "--duration", "a duration") if args.duration else None
    dt = _positive_time(args.dt, "--dt", "a time step") if args.dt else None
    out = run_out(args)
    check_output(out, "--out")  # a device, directory, special path: refused first
    output_format(out, "--out")
    if args.record_every is not None and args.record_every < 1:
        raise SNSError.at(Loc("--record-every"), f"--record-every {args.record_every} is not a positive "
                          "number of steps", "an integer >= 1")
    if args.threads < 1:
        raise SNSError.at(Loc("--threads"), f"--threads {args.threads} is not a positive number",
                          "an integer >= 1")
    for flag, value in (("--video", args.video), ("--video-size", args.video_size),
                        ("--video-fps", args.video_fps), ("--video-codec", args.video_codec),
                        ("--no-time-overlay", args.no_time_overlay or None)):
        if value is not None and not args.body:
            raise SNSError.at(Loc(flag), f"{flag} applies to a closed-loop run only",
                              f"{flag} together with --body MAPPING")
        if value is not None and flag != "--video" and not args.video:
            raise SNSError.at(Loc(flag), f"{flag} applies to a video only",
                              f"{flag} together with --video FILE")
    if args.param and str(args.network).endswith(".snsc"):
        raise SNSError.at(Loc("--param"), "--param does not apply to a compiled .snsc (its parameters were "
                          "fixed by 'sns compile')", "the network's YAML file, or no --param")
    patterns = split_patterns(args.record)
    if args.body:
        try:
            from .body.closed_loop import run_closed_loop_cli
        except ImportError as exc:
            raise SNSError.at(
                Loc("--body"), f"the body runner is not available ({exc})", "an installed sns_compiler.body"
            ) from None
        args.out = out
        return run_closed_loop_cli(args, duration, dt)
    net = compile_file(args.network, _params(args.param))
    if duration is None:
        duration = net.meta.get("duration")
        if duration is None:
            raise SNSError.at(Loc("--duration"), f"{args.network} sets no simulation.duration",
                              "--duration, e.g. 5s or 200ms, or 'simulation: {duration: 5 s}' in the file")
    sim = Simulator(net, dt, threads=args.threads)
    check_samples(duration, sim.dt, args)
    record = record_names(net.names, patterns)
    stimuli = list(net.meta.get("stimuli", []))
    scales = list(net.ch_scale)
    for text in args.stim or []:
        stimuli.append(parse_cli_stimulus(text, net.input_names, scales))
    t0 = time.perf_counter()
    from .progress import Progress

    bar = Progress(duration / 1000.0, "run", "s simulated", enabled=sys.stderr.isatty() and duration >= 2000)
    try:
        rec = sim.run(
            duration,
            record=record,
            stimuli=stimuli,
            record_every=args.record_every or 1,
            progress=(lambda done, total: bar.update(done / 1000.0)) if bar.enabled else None,
        )
    except SNSError as exc:  # at the flag that caused it: --record, --dt or --duration
        text = str(exc)
        if "matches no neuron" in text:
            flag = "--record"
        elif "steps" in text and args.dt:
            flag = "--dt"
        else:
            flag = "--duration"
        raise SNSError(
            Diagnostic(Loc(flag), d.message, d.expected, d.notes) if d.loc is None else d
            for d in exc.diagnostics
        ) from None
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    rec.save(out, "--out")
    simulated = (rec.t[-1] - rec.t[0]) / 1000.0 if len(rec.t) else 0.0
    state = ""
    if not rec.complete:
        state = " (stopped: non-finite state)" if rec.nonfinite else " (interrupted: partial recording saved)"
    print(
        f"wrote {out}: {len(rec.names)} traces × {len(rec.t)} samples, {simulated:.3f} s simulated "
        f"in {wall:.3f} s (real-time factor {simulated / wall if wall else float('inf'):.1f}){state}"
    )
    if rec.nonfinite:
        sys.stderr.write(f"{Diagnostic(Loc(args.network), rec.nonfinite, 'a finite state')}\n")
        return EXIT_NONFINITE
    return 0 if rec.complete else EXIT_INTERRUPTED


def record_names(names: list[str], patterns: list[str]) -> list[str] | None:
    """The neuron names ``--record`` patterns select (:mod:`sns_compiler.names`), in pattern
    order; ``None`` (the network file's ``record``, else every neuron) without patterns."""
    if not patterns:
        return None
    from .names import select

    idx = select(names, patterns, "--record", "neuron", label="record pattern")
    if len(idx) == len(names) and idx == list(range(len(names))):
        return None  # every neuron, in network order: the simulator's own default
    return [names[i] for i in idx]


def cmd_plot(args: argparse.Namespace) -> int:
    """``sns plot``: draw a recording (.npz of ``sns run`` or ``sns walk``) to a figure.

    Open loop: the membrane potentials of the traces ``--names`` selects (up to 24 by default).
    Closed loop: also joint angles, the body pose and the stance bars of the feet.

    Args:
        args: the parsed command line (``run``, ``out``, ``names``, ``title``).

    Returns:
        The exit status, 0.

    Raises:
        SNSError: a figure extension other than .png, .svg or .pdf, an output path that cannot
            be written, a file that is not a readable recording, or a ``--names`` pattern that
            matches no recorded trace.
    """
    from .fileio import check_output, figure_format
    from .names import select, split_patterns
    from .plotting import plot_recording
    from .recording import Recording

    figure_format(args.out, "--out")
    check_output(args.out, "--out")
    rec = Recording.load(args.run)
    patterns = split_patterns(args.names)
    idx = select(rec.names, patterns, "--names", "recorded trace") if patterns else None
    n = plot_recording(rec, args.out, idx, title=args.title or Path(args.run).name, flag="--out")
    print(f"wrote {args.out} ({n} traces" + (", body state" if rec.has_body else "") + ")")
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    """``sns schema``: the JSON Schema of network files (from the pydantic models), printed or,
    with ``--out``, written atomically.

    Args:
        args: the parsed command line (``out``).

    Returns:
        The exit status, 0.

    Raises:
        SNSError: an output path that cannot be written.
    """
    from .models import json_schema

    text = json.dumps(json_schema(), indent=2)
    if args.out:
        from .fileio import atomic_write_text

        atomic_write_text(args.out, text + "\n", "--out")
    else:
        print(text)
    return 0


NAMES_HELP = ("name patterns, comma-separated or repeated: '*' and '?' wildcards, 'layer[3]' a group "
              "member, 'layer[1:3]' members 1-2, 'layer' the whole group (docs/cli.md, 'Names')")


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("sns-compiler")
    except Exception:  # noqa: BLE001 - not installed as a distribution (plain PYTHONPATH)
        from . import __version__

        return __version__


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``sns`` with every subcommand, including those of the modules in
    :data:`EXTRA_COMMAND_MODULES` that can be imported here.

    The parser's own errors (an unknown flag, a missing argument) print the usage and exit with
    status 2, like every other input error.

    Returns:
        The parser; each subcommand sets ``func``, the function that runs it.
    """
    p = _Parser(
        prog="sns",
        description="Compile and run synthetic nervous systems from YAML.",
        epilog="exit codes: 0 ok; 2 bad input (file:line:col messages); 3 'sns run' stopped on a "
        "non-finite (NaN or infinite) state, the recording up to there saved; 130 interrupted "
        "(SIGINT or SIGTERM), the partial recording saved. Limits on input sizes: environment "
        "variables SNS_MAX_* (docs/language.md, 'Limits').",
    )
    p.add_argument("--version", action="version", version=f"sns-compiler {_version()}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def net_cmd(name: str, help_: str) -> argparse.ArgumentParser:
        c = sub.add_parser(name, help=help_)
        c.add_argument("network", help="network YAML file")
        c.add_argument("--param", action="append", metavar="NAME=VALUE", help="override a top-level param")
        c.add_argument(
            "--allow-outside",
            action="store_true",
            help="allow imports and data files outside the network's directory tree and the shipped library",
        )
        return c

    c = net_cmd("validate", "check a network file and its imports (or a body mapping file)")
    c.add_argument("--body", help="also check a body mapping file (a path, or a shipped body's name such as "
                   "'simroach2') and that its neuron names bind")
    c.set_defaults(func=cmd_validate)
    c = net_cmd("inspect", "summarise neurons, synapses, instances and ports")
    c.add_argument("--neurons", action="store_true", help="list every neuron with its parameters")
    c.add_argument("--synapses", action="store_true", help="list every synapse")
    c.add_argument("--json", action="store_true", help="machine-readable summary (with the lists asked for)")
    c.set_defaults(func=cmd_inspect)
    c = net_cmd("graph", "draw the network")
    c.add_argument("--out", required=True, help="output file: .svg, .png, .pdf or .dot")
    c.add_argument("--view", choices=("authoring", "flat"), default="authoring")
    c.set_defaults(func=cmd_graph)
    c = net_cmd("compile", "compile to a .snsc file")
    c.add_argument("-o", "--output", required=True)
    c.add_argument(
        "--compact",
        action="store_true",
        help="float32 synaptic weights (12 B/synapse): faster for networks far beyond cache size",
    )
    c.set_defaults(func=cmd_compile)
    c = net_cmd("run", "simulate a network (optionally closed loop with a body)")
    c.epilog = (
        "exit codes: 0 ok; 2 bad input; 3 the state became NaN or infinite (the message names the "
        "first such neuron and the time; the recording up to the step before is saved), or with "
        "--body the run was stopped as failed; 130 interrupted by SIGINT or SIGTERM (the partial "
        "recording is saved). Recording format: docs/recording.md."
    )
    c.add_argument("--duration", help="e.g. 5s or 200ms (default: the file's simulation.duration)")
    c.add_argument("--dt", help="neural time step, e.g. 0.1ms (default: the file's, else 0.1 ms; with "
                   "--body the mapping's)")
    c.add_argument("--record", action="append", metavar="PATTERNS",
                   help="neurons to record (default: the file's 'record', else all): " + NAMES_HELP)
    c.add_argument("--record-every", type=int, default=None,
                   help="record every N neural steps (default 1; with --body the number of steps in 1 ms, "
                   "and N must be a multiple of the steps per physics step)")
    c.add_argument(
        "--stim",
        action="append",
        metavar="INPUT:KIND:k=v,...",
        help="add a stimulus, e.g. drive:step:value=2nA,start=1s",
    )
    c.add_argument("--out", help="recording: .npz (read by 'sns plot') or .csv (a table); default "
                   "NETWORK-NAME.npz in the current directory")
    c.add_argument(
        "--threads",
        type=int,
        default=1,
        help="threads for the neural kernel (default 1; pays only for large networks on idle cores)",
    )
    c.add_argument("--body", help="closed loop with PyBullet: a body mapping YAML or a shipped body's "
                   "name (e.g. simroach2)")
    c.add_argument("--video", help="with --body: render an .mp4 (or .gif) headless")
    c.add_argument("--video-size", metavar="WxH", help="with --video: frame size in pixels (default 320x240)")
    c.add_argument("--video-fps", type=float, help="with --video: frames per second (default 30)")
    c.add_argument("--video-codec", choices=("auto", "h264", "mpeg4"),
                   help="with --video (.mp4): H.264 when ffmpeg has an encoder for it (auto, the default), "
                   "else MPEG-4 part 2")
    c.add_argument("--no-time-overlay", action="store_true",
                   help="with --video: no simulated-time label in the frames")
    c.set_defaults(func=cmd_run)
    c = sub.add_parser("plot", help="plot a recording (open loop: traces; closed loop: traces, joint "
                       "angles, body pose, stance)")
    c.add_argument("run", help=".npz from 'sns run' or 'sns walk'")
    c.add_argument("--out", required=True, help="figure: .png, .svg or .pdf")
    c.add_argument("--names", action="append", metavar="PATTERNS",
                   help="traces to draw (default: up to 24): " + NAMES_HELP)
    c.add_argument("--title")
    c.set_defaults(func=cmd_plot)
    c = sub.add_parser("schema", help="print the JSON Schema of network files")
    c.add_argument("--out")
    c.set_defaults(func=cmd_schema)
    _extra_commands(sub, p)
    return p


EXTRA_COMMAND_MODULES = (
    "sns_compiler.library_cli",
    "sns_compiler.design.cli",
    "sns_compiler.body.walk",
    "sns_compiler.sweep.cli",
    "sns_compiler.importers.animatlab.cli",
)
"""Modules whose ``register(sub)`` adds their subcommands (``sns lib``, ``sns design``, ``sns walk``,
``sns sweep``, ``sns import``) to the parser; one that needs a missing optional package is left
out and named in ``sns --help``."""


def _extra_commands(sub: Any, parser: argparse.ArgumentParser | None = None) -> None:
    """Commands of later subsystems (library listing, design tools, walking) register here.

    A module that cannot be imported because an optional third-party package is missing is left
    out and named in ``sns --help`` (with the package); any other failure (a broken module, an
    import error inside sns_compiler, no ``register``) is reported on stderr at every call, so it
    is never silently dropped.
    """
    unavailable: list[str] = []
    for modname in EXTRA_COMMAND_MODULES:
        try:
            mod = __import__(modname, fromlist=["register"])
            mod.register(sub)
        except ModuleNotFoundError as exc:
            missing = exc.name or ""
            if missing and not missing.startswith("sns_compiler"):
                unavailable.append(f"{modname.rsplit('.', 1)[-1]} (needs the package '{missing}')")
                continue
            sys.stderr.write(f"sns: warning: commands of {modname} are unavailable: {exc}\n")
        except Exception as exc:  # noqa: BLE001 - reported, never fatal for the other commands
            sys.stderr.write(
                f"sns: warning: commands of {modname} are unavailable: {type(exc).__name__}: {exc}\n"
            )
    if unavailable and parser is not None:
        parser.epilog = (parser.epilog or "") + " Unavailable here: " + "; ".join(unavailable) + "."


def _join_negative_values(parser: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """``--duration -1s`` as ``--duration=-1s``: argparse takes a value starting with '-' for an
    option unless it is a plain number; a flag that takes a value followed by ``-<digit>...`` or
    ``-.<digit>...`` gets it joined (so that the value's own check reports it)."""
    import re

    takes_value: set[str] = set()

    def walk(p: argparse.ArgumentParser) -> None:
        for act in p._actions:
            if isinstance(act, argparse._SubParsersAction):
                for sp in act.choices.values():
                    walk(sp)
            elif act.option_strings and act.nargs is None and not isinstance(
                act, argparse._StoreConstAction | argparse._StoreTrueAction | argparse._StoreFalseAction
                | argparse._HelpAction | argparse._VersionAction | argparse._CountAction
            ):  # store and append actions: one value each
                takes_value.update(act.option_strings)

    walk(parser)
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in takes_value and i + 1 < len(argv) and re.match(r"-\.?\d", argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    """Run one ``sns`` command line, the entry point of the ``sns`` script.

    A negative value given as a separate word (``--duration -1s``) is joined to its flag so
    that the flag's own check reports it. Imports and data files are confined to the network's
    directory tree and the shipped library unless ``--allow-outside`` is given. SIGTERM is
    handled as an interrupt for the time of the command (the previous handler is restored).

    Args:
        argv: the arguments after ``sns``; default ``sys.argv[1:]``.

    Returns:
        The exit status: 0 ok; 2 bad input (every diagnostic printed to stderr, one a line,
        then their number when there are several; no traceback); 3 a run stopped on a
        non-finite state or as failed; 130 interrupted (SIGINT or SIGTERM); 0 also when stdout
        is a closed pipe.
    """
    import signal

    from .fileio import confined, sigterm_as_interrupt

    parser = build_parser()
    args = parser.parse_args(_join_negative_values(parser, list(sys.argv[1:] if argv is None else argv)))
    previous = signal.getsignal(signal.SIGTERM)
    sigterm_as_interrupt()
    try:
        if hasattr(args, "allow_outside"):
            with confined(args.allow_outside):
                return int(args.func(args) or 0)
        return int(args.func(args) or 0)
    except SNSError as exc:
        for d in exc.diagnostics:
            sys.stderr.write(f"{d}\n")
        n = len(exc.diagnostics)
        if n > 1:
            sys.stderr.write(f"{n} errors\n")
        return EXIT_INPUT
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return 0
    finally:
        with contextlib.suppress(ValueError, OSError, TypeError):
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    raise SystemExit(main())
