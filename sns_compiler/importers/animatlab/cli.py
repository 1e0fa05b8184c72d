"""``sns import animatlab FILE -o OUT.yaml [--json] [--strict]``.

Prints the coverage report (a table, or JSON with ``--json``) and writes one network file per
neural module. With ``--strict`` any element that is not imported is an error (exit 2) and
nothing is written. Bad input (malformed XML, a file that is not AnimatLab, dangling IDs, entity
declarations, external entities) is one error with its line, exit 2, and nothing is written.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from ...errors import Diagnostic, Loc, SNSError


def register(sub: Any) -> None:
    """Add ``import animatlab`` to the ``sns`` command line."""
    imp = sub.add_parser(
        "import", help="import a model from another tool: 'sns import animatlab FILE -o OUT.yaml'"
    )
    tools = imp.add_subparsers(dest="tool", metavar="TOOL", required=True)
    c = tools.add_parser(
        "animatlab",
        help="an AnimatLab 2 project (.aproj) or standalone simulation (.asim)",
        description="Import an AnimatLab 2 file: one network YAML per neural module, and a coverage "
        "report of what was and was not mapped (docs/animatlab.md).",
    )
    c.add_argument("file", help="the .aproj or .asim file")
    c.add_argument(
        "-o",
        "--out",
        required=True,
        help="output network file (.yaml); with several modules the module names are appended",
    )
    c.add_argument("--json", action="store_true", help="print the coverage report as JSON")
    c.add_argument("--strict", action="store_true", help="any element not imported is an error (exit 2)")
    c.set_defaults(func=cmd_import_animatlab)


def cmd_import_animatlab(args: argparse.Namespace) -> int:
    """``sns import animatlab``: import the file, write the network files, print the coverage
    report (a table, or JSON with ``--json``).

    Args:
        args: the parsed command line (``file``, ``out``, ``json``, ``strict``).

    Returns:
        The exit status, 0.

    Raises:
        SNSError: bad input (with its line; nothing is written), an output that would overwrite
            the file being imported, a file with no IntegrateFireSim module, or with
            ``--strict`` one diagnostic per element that is not imported.
    """
    from pathlib import Path

    from . import import_file, output_paths, write_outputs

    result = import_file(args.file)
    src = Path(args.file).resolve()
    for p in output_paths(result, args.out):
        if p.resolve() == src:
            raise SNSError.at(
                Loc("-o"),
                f"the output {str(p)!r} is the AnimatLab file being imported; nothing was written",
                "another file name, e.g. the same name with .yaml",
            )
    cov = result.coverage
    if args.strict and cov.n_unmapped:
        diags = [
            Diagnostic(
                u.element.loc,
                f"{kind} {u.element.label()} is not imported: {u.reason}",
                "only elements that map (--strict)",
            )
            for kind in cov.kinds()
            for u in cov.unmapped.get(kind, [])
        ]
        diags.append(
            Diagnostic(
                Loc(args.file),
                f"--strict: {cov.n_unmapped} element(s) not imported; nothing was written",
                "a file every element of which maps",
            )
        )
        raise SNSError(diags)
    if not result.outputs:
        raise SNSError.at(
            Loc(args.file),
            "the file has no IntegrateFireSim neural module (its neural modules: "
            + (", ".join(f"'{m.module_type}'" for m in result.project.modules) or "none")
            + "); nothing was written",
            "an AnimatLab file with an IntegrateFireSim (non-spiking) neural module",
        )
    write_outputs(result, args.out)
    print(json.dumps(cov.as_dict(), indent=2) if args.json else cov.table())
    return 0
