"""``sns design posture|passive|muscles|tune|report|all`` (registered by sns_compiler.cli)."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from ..errors import SNSError

DEFAULT_BODY = "simroach2"  # a shipped body (sns_compiler.resources); a mapping path works too
"""``--body`` by default: a shipped body's name (a mapping path works too)."""
DEFAULT_OUT = "bodies/simroach2/generated/params.yaml"
"""Where the shipped body's generated parameters live in the checkout (without ``--out`` the
file the mapping imports is written)."""
DEFAULT_FIG = "out/design"
"""``--figures`` by default (created if missing)."""
STAGES = ("posture", "passive", "muscles", "tune", "report", "all")
"""The stages of ``sns design``, in the order ``all`` runs them."""


def register(sub) -> None:
    """Add the ``design`` subcommand to the ``sns`` parser.

    Args:
        sub: the subparsers object of ``sns`` (``parser.add_subparsers()``).
    """
    p = sub.add_parser(
        "design",
        help="the SimRoach2 design process (paper §2.5): rest posture, passive "
        "joints, muscles, PI tuning of every joint, report",
    )
    p.add_argument("stage", choices=STAGES, help="which stage ('all' runs them in order)")
    p.add_argument("--body", default=DEFAULT_BODY,
                   help=f"mapping file or a shipped body's name (default {DEFAULT_BODY}); the generated "
                   "files are written beside the mapping unless --out is given")
    p.add_argument(
        "--out",
        default=None,
        help="generated params file; intermediates go next to it (default: the file the mapping imports)",
    )
    p.add_argument(
        "--figures",
        default=DEFAULT_FIG,
        help=f"figure directory, created if missing (default {DEFAULT_FIG}); the generated files' "
        "directory is created too",
    )
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes for 'tune' (default 2)")
    p.add_argument("--scheduler", default=None, help="tcp://host:port of a running Dask scheduler ('tune')")
    p.add_argument("--joints", default=None,
                   help="joints to tune: name patterns, comma-separated, as for 'sns run --record' "
                   "(docs/cli.md, 'Names'; default all)")
    p.add_argument(
        "--budget", type=int, default=None, help="max objective evaluations per joint ('tune', default 400)"
    )
    p.add_argument(
        "--refine",
        type=int,
        default=None,
        help="body-rig evaluations per joint refining the 1-DOF optimum ('tune', default 30; 0: "
        "validate only)",
    )
    p.add_argument(
        "--pi-param",
        action="append",
        default=None,
        metavar="NAME=VALUE",
        help="extra pi_controller template parameter for the tuning rigs, e.g. 'C=2 nF' (repeatable; "
        "default: pi_params of design.yaml beside the mapping; recorded in tuning.yaml; the walking "
        "network must use the same values)",
    )
    p.set_defaults(func=main)


def _design_defaults(body: Path) -> list[str]:
    """``pi_params`` from ``design.yaml`` beside the mapping, as NAME=VALUE strings (may be empty).

    The file records the body's controller choices that tuning and the walking network share,
    so that a clean checkout tunes with them by one command.
    """
    from ..errors import Loc
    from ..yamlio import load_yaml

    path = body.parent / "design.yaml"
    if not path.is_file():
        return []
    data, marks = load_yaml(path)
    if not isinstance(data, dict) or set(data) - {"pi_params", "doc"}:
        extra = sorted(set(data) - {"pi_params", "doc"}) if isinstance(data, dict) else []
        raise SNSError.at(
            marks.loc((extra[0],), key=True) if extra else Loc(str(path), 1, 1),
            f"unexpected content in {path.name}" + (f": key '{extra[0]}'" if extra else ""),
            "keys 'doc' and 'pi_params' (a mapping of pi_controller parameters)",
        )
    pp = data.get("pi_params") or {}
    if not isinstance(pp, dict):
        raise SNSError.at(
            marks.loc(("pi_params",)), "'pi_params' must be a mapping", "NAME: VALUE pairs, e.g. C: '2 nF'"
        )
    return [f"{k}={v}" for k, v in pp.items()]


TUNE_FLAGS = {"workers": 2, "scheduler": None, "joints": None, "budget": 400, "refine": 30, "pi_param": []}
"""The flags that apply to the ``tune`` stage (and ``all``) only, with their defaults."""


def _check(args) -> tuple[Path, Path]:
    from ..errors import Loc
    from ..resources import resolve_body

    for name, default in TUNE_FLAGS.items():
        flag = "--" + name.replace("_", "-")
        if getattr(args, name) is not None and args.stage not in ("tune", "all"):
            raise SNSError.at(Loc(flag), f"{flag} applies to 'sns design tune' (or 'all') only, not to "
                              f"'{args.stage}'", f"no {flag} with '{args.stage}'")
        if getattr(args, name) is None:
            setattr(args, name, list(default) if isinstance(default, list) else default)
    args.body = str(resolve_body(args.body, "--body"))
    body = Path(args.body)
    if not body.is_file():
        raise SNSError.at(None, f"--body {args.body}: file not found", "a mapping YAML, e.g. " + DEFAULT_BODY)
    if args.workers < 1:
        raise SNSError.at(None, f"--workers {args.workers}", "an integer >= 1")
    if args.budget < 10:
        raise SNSError.at(None, f"--budget {args.budget}", "an integer >= 10 (evaluations per joint)")
    if args.refine < 0:
        raise SNSError.at(None, f"--refine {args.refine}", "an integer >= 0 (body-rig evaluations per joint)")
    if args.scheduler is not None and not re.match(
        r"^(tcp|tls|inproc|ucx)://[^\s:]+(:\d+)?$", args.scheduler
    ):
        raise SNSError.at(None, f"--scheduler {args.scheduler!r}", "an address like tcp://127.0.0.1:8786")
    if args.out is None:
        from ..yamlio import load_yaml

        data, _ = load_yaml(body)
        imp = data.get("import") if isinstance(data, dict) else None
        if imp is not None and not isinstance(imp, str):
            raise SNSError.at(None, f"--body {args.body}: 'import' is not a file name", "import: PATH")
        if not imp:
            raise SNSError.at(None, f"--body {args.body} imports no params file", "give --out PATH")
        out = body.parent / imp
        from ..resources import is_installed_data

        if is_installed_data(out):
            raise SNSError.at(
                None,
                f"--body {args.body}: its generated parameters ({out}) are part of the installed "
                "package, which a design run must not change",
                "--out PATH for the files this run writes (or work in a checkout of the repository)",
            )
    else:
        out = Path(args.out)
        if out.suffix not in (".yaml", ".yml"):
            raise SNSError.at(None, f"--out {args.out}", "a .yaml file path")
    from .. import fileio

    # checked (and created) before any stage writes its files: a bad --figures must not leave
    # a stage's output half written
    return out, fileio.output_directory(args.figures, "--figures")


def _pi_params(items: list[str]) -> dict[str, str]:
    from ..testing import template_params
    from .rig import LIB

    known = {p.name for p in template_params(LIB, "pi_controller")} - {"theta_min", "theta_max"}
    out = {}
    for it in items:
        name, sep, value = it.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not value or name not in known:
            raise SNSError.at(
                None, f"--pi-param {it!r}", f"NAME=VALUE with NAME one of {', '.join(sorted(known))}"
            )
        out[name] = value
    return out


def main(args: argparse.Namespace) -> int:
    """``sns design STAGE``: run one stage of the design process, or all five in order.

    The stages are ``posture`` (rest posture), ``passive`` (passive joint elements),
    ``muscles`` (the params file the mapping imports), ``tune`` (PI tuning of every joint,
    :func:`sns_compiler.design.tune.run_tune`) and ``report``; docs/design.md describes each.
    Without ``--pi-param`` the ``pi_params`` of ``design.yaml`` beside the mapping apply.

    Args:
        args: the parsed command line (``stage``, ``body``, ``out``, ``figures``, and for
            ``tune``/``all`` ``workers``, ``scheduler``, ``joints``, ``budget``, ``refine``,
            ``pi_param``).

    Returns:
        The exit status, 0.

    Raises:
        SNSError: a tune flag given to another stage, a missing body, ``--workers`` below 1,
            ``--budget`` below 10, ``--refine`` below 0, a malformed ``--scheduler`` address, an
            ``--out`` that is not a .yaml file (or no ``--out`` for a mapping that imports no
            params file), an unknown ``--pi-param`` name, a bad ``design.yaml``, or any problem
            of a stage.
    """
    from . import stages as st

    out, fig = _check(args)
    pi_params = _pi_params(args.pi_param or _design_defaults(Path(args.body)))
    body = st.load_body(args.body)
    todo = ["posture", "passive", "muscles", "tune", "report"] if args.stage == "all" else [args.stage]
    for stage in todo:
        print(f"== sns design {stage}", flush=True)
        if stage == "posture":
            st.run_posture(body, out, fig)
        elif stage == "passive":
            st.run_passive(body, out, fig)
        elif stage == "muscles":
            st.run_muscles(body, out, fig)
        elif stage == "tune":
            from .tune import run_tune

            run_tune(
                body,
                out,
                fig,
                workers=args.workers,
                scheduler=args.scheduler,
                joints=args.joints,
                budget=args.budget,
                refine=args.refine,
                pi_params=pi_params,
                log=lambda s: print(s, flush=True),
            )
        elif stage == "report":
            from .report import run_report

            s = run_report(body, out, fig)
            print(s)
    return 0
