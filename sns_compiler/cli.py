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
EXIT_NONFINITE = 3  # sns run: the state became NaN or infinite; the recording up to there is saved
EXIT_INTERRUPTED = 130  # SIGINT or SIGTERM; a partial recording is saved


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own errors: usage + message, exit 2
        self.print_usage(sys.stderr)
        sys.stderr.write(f"sns: error: {escape_controls(message)}\n")
        raise SystemExit(EXIT_INPUT)


def _quantity(text: str, dim: str, flag: str) -> float:
    from .units import UnitError, parse_quantity

    try:
        return parse_quantity(text, dim).value
    except UnitError as exc:
        raise SNSError.at(
            Loc(flag, 1, exc.offset + 1),
            f"{flag} {text!r}: {exc.message}",
            f"a {dim} such as " + {"time": "'5 s' or '200 ms'"}.get(dim, "a quantity"),
        ) from None


def _params(items: list[str] | None) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise SNSError.at(Loc("--param"), f"'{item}' is not NAME=VALUE", "e.g. --param delta='0.1 mV'")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def _progress(label: str) -> Any:
    state = {"last": 0.0, "t0": time.perf_counter()}

    def report(done: float, total: float) -> None:
        now = time.perf_counter()
        if now - state["last"] < 1.0 and done < total:
            return
        state["last"] = now
        frac = done / total if total else 1.0
        sys.stderr.write(f"\r{label}: {done / 1000:.2f}/{total / 1000:.2f} s simulated ({100 * frac:.0f} %)")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return report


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
    from .elaborate import elaborate

    if args.body is None and _is_mapping_file(args.network):
        print(_validate_mapping(args.network, None))
        return 0
    g = elaborate(args.network, _params(args.param))
    print(
        f"{args.network}: ok ({g.n_neurons} neurons, {g.n_synapses} synapses, {len(g.instances)} instances)"
    )
    if args.body:
        print(_validate_mapping(args.body, g))
    return 0


def cmd_inspect(args: argparse.Namespace) -> int:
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
    from .drawing import draw
    from .elaborate import elaborate
    from .fileio import check_output

    check_output(args.out, "--out")
    g = elaborate(args.network, _params(args.param))
    how = draw(g, args.out, args.view, "--out")
    print(f"wrote {args.out} ({args.view} view, {how})")
    return 0


def cmd_compile(args: argparse.Namespace) -> int:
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


def cmd_run(args: argparse.Namespace) -> int:
    from . import compile_file
    from .simulator import Simulator
    from .stimuli import parse_cli_stimulus

    duration = _quantity(args.duration, "time", "--duration")
    if duration <= 0:
        raise SNSError.at(
            Loc("--duration"), f"--duration {args.duration!r} is not positive", "a duration > 0"
        )
    dt = _quantity(args.dt, "time", "--dt") if args.dt else None
    if dt is not None and dt <= 0:
        raise SNSError.at(Loc("--dt"), f"--dt {args.dt!r} is not positive", "a time step > 0")
    from .fileio import check_output

    check_output(args.out, "--out")  # a device, directory, special path: refused first
    suffix = Path(args.out).suffix.lower()
    if suffix != ".npz":
        found = suffix or "(none)"
        raise SNSError.at(Loc("--out"), f"--out {args.out!r}: unknown recording format '{found}'",
                          "a .npz file")
    if args.record_every is not None and args.record_every < 1:
        raise SNSError.at(Loc("--record-every"), f"--record-every {args.record_every} is not a positive "
                          "number of steps", "an integer >= 1")
    if getattr(args, "video", None) and not args.body:
        raise SNSError.at(Loc("--video"), "--video applies to a closed-loop run only",
                          "--video together with --body MAPPING")
    if args.body:
        try:
            from .body.closed_loop import run_closed_loop_cli
        except ImportError as exc:
            raise SNSError.at(
                Loc("--body"), f"the body runner is not available ({exc})", "an installed sns_compiler.body"
            ) from None
        return run_closed_loop_cli(args, duration, dt)
    net = compile_file(args.network, _params(args.param))
    sim = Simulator(net, dt, threads=args.threads)
    stimuli = list(net.meta.get("stimuli", []))
    scales = list(net.ch_scale)
    for text in args.stim or []:
        stimuli.append(parse_cli_stimulus(text, net.input_names, scales))
    record = args.record or None
    t0 = time.perf_counter()
    try:
        rec = sim.run(
            duration,
            record=record,
            stimuli=stimuli,
            record_every=args.record_every,
            progress=_progress("run") if duration >= 2000 and sys.stderr.isatty() else None,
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
    wall = time.perf_counter() - t0
    rec.save(args.out, "--out")
    simulated = (rec.t[-1] - rec.t[0]) / 1000.0 if len(rec.t) else 0.0
    state = ""
    if not rec.complete:
        state = " (stopped: non-finite state)" if rec.nonfinite else " (interrupted: partial recording saved)"
    print(
        f"wrote {args.out}: {len(rec.names)} traces × {len(rec.t)} samples, {simulated:.3f} s simulated "
        f"in {wall:.3f} s (real-time factor {simulated / wall if wall else float('inf'):.1f}){state}"
    )
    if rec.nonfinite:
        sys.stderr.write(f"{Diagnostic(Loc(args.network), rec.nonfinite, 'a finite state')}\n")
        return EXIT_NONFINITE
    return 0 if rec.complete else EXIT_INTERRUPTED


def cmd_plot(args: argparse.Namespace) -> int:
    from .fileio import check_output, figure_format
    from .plotting import plot_recording
    from .simulator import Recording

    figure_format(args.out, "--out")
    check_output(args.out, "--out")
    rec = Recording.load(args.run)
    if args.names:
        import fnmatch

        for pat in args.names:
            if not any(fnmatch.fnmatchcase(n, pat) for n in rec.names):
                raise SNSError.at(Loc("--names"), f"--names {pat!r} matches no recorded trace",
                                  "a pattern matching one of: " + ", ".join(rec.names[:8])
                                  + (" ..." if len(rec.names) > 8 else ""))
    n = plot_recording(rec, args.out, args.names, title=args.title or Path(args.run).name, flag="--out")
    print(f"wrote {args.out} ({n} traces)")
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    from .models import json_schema

    text = json.dumps(json_schema(), indent=2)
    if args.out:
        from .fileio import atomic_write_text

        atomic_write_text(args.out, text + "\n", "--out")
    else:
        print(text)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="sns",
        description="Compile and run synthetic nervous systems from YAML.",
        epilog="exit codes: 0 ok; 2 bad input (file:line:col messages); 3 'sns run' stopped on a "
        "non-finite (NaN or infinite) state, the recording up to there saved; 130 interrupted "
        "(SIGINT or SIGTERM), the partial recording saved. Limits on input sizes: environment "
        "variables SNS_MAX_* (docs/language.md, 'Limits').",
    )
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def net_cmd(name: str, help_: str) -> argparse.ArgumentParser:
        c = sub.add_parser(name, help=help_)
        c.add_argument("network", help="network YAML file")
        c.add_argument("--param", action="append", metavar="NAME=VALUE", help="override a top-level param")
        c.add_argument(
            "--allow-outside",
            action="store_true",
            help="allow imports and data files outside the network's directory tree and networks/lib",
        )
        return c

    c = net_cmd("validate", "check a network file and its imports (or a body mapping file)")
    c.add_argument("--body", help="also check a body mapping file and that its neuron names bind")
    c.set_defaults(func=cmd_validate)
    c = net_cmd("inspect", "summarise neurons, synapses, instances and ports")
    c.add_argument("--neurons", action="store_true", help="list every neuron with its parameters")
    c.add_argument("--synapses", action="store_true", help="list every synapse")
    c.add_argument("--json", action="store_true", help="machine-readable summary")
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
        "first such neuron and the time; the recording up to the step before is saved); 130 "
        "interrupted by SIGINT or SIGTERM (the partial recording is saved)"
    )
    c.add_argument("--duration", required=True, help="e.g. 5s or 200ms")
    c.add_argument("--dt", help="neural time step, e.g. 0.1ms (default: the file's, else 0.1 ms)")
    c.add_argument("--record", action="append", metavar="GLOB", help="neuron names to record (repeatable)")
    c.add_argument("--record-every", type=int, default=1, help="record every N steps")
    c.add_argument(
        "--stim",
        action="append",
        metavar="INPUT:KIND:k=v,...",
        help="add a stimulus, e.g. drive:step:value=2nA,start=1s",
    )
    c.add_argument("--out", required=True, help="output .npz")
    c.add_argument(
        "--threads",
        type=int,
        default=1,
        help="threads for the neural kernel (default 1; pays only for large networks on idle cores)",
    )
    c.add_argument("--body", help="body mapping YAML (closed loop with PyBullet)")
    c.add_argument("--video", help="with --body: render an .mp4 (or .gif) headless")
    c.set_defaults(func=cmd_run)
    c = sub.add_parser("plot", help="plot a recording")
    c.add_argument("run", help=".npz from 'sns run'")
    c.add_argument("--out", required=True)
    c.add_argument("--names", action="append", metavar="GLOB")
    c.add_argument("--title")
    c.set_defaults(func=cmd_plot)
    c = sub.add_parser("schema", help="print the JSON Schema of network files")
    c.add_argument("--out")
    c.set_defaults(func=cmd_schema)
    _extra_commands(sub)
    return p


def _extra_commands(sub: Any) -> None:
    """Commands of later subsystems (library listing, design tools) register here if present."""
    for modname in ("sns_compiler.library_cli", "sns_compiler.design.cli", "sns_compiler.body.walk",
                    "sns_compiler.sweep.cli"):
        try:
            mod = __import__(modname, fromlist=["register"])
        except ImportError:
            continue
        mod.register(sub)


def main(argv: list[str] | None = None) -> int:
    import signal

    from .fileio import confined, sigterm_as_interrupt

    parser = build_parser()
    args = parser.parse_args(argv)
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
