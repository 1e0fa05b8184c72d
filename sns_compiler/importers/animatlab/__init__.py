"""Import AnimatLab 2 models: ``.aproj`` GUI projects and ``.asim`` standalone simulations.

    from sns_compiler.importers.animatlab import import_file, write_outputs
    result = import_file("SimpleCPG.aproj")        # parse, map, report; nothing written
    print(result.coverage.table())
    write_outputs(result, "cpg.yaml")              # one network file per neural module

Each IntegrateFireSim neural module becomes one network file (neurons, graded synapse types and
synapses, persistent-sodium neurons, current stimuli, the charts' recorded neurons, the time step
and the end time). Everything that is not mapped is listed in the coverage report with its
AnimatLab name and ID. The mapping and its units are documented in docs/animatlab.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ... import fileio
from ...errors import Loc, SNSError
from .aproj import read_aproj
from .asim import read_asim
from .coverage import Coverage
from .mapping import ModuleOutput, map_project, sanitise
from .model import Project
from .xmlread import read_xml

__all__ = ["ImportResult", "check_outputs", "import_file", "output_paths", "read_project", "write_outputs"]


@dataclass
class ImportResult:
    """The parsed file, one network file per neural module (text), and the coverage report."""

    project: Project
    outputs: list[ModuleOutput]
    coverage: Coverage


def read_project(path: str | Path) -> Project:
    """Parse an AnimatLab file into the element model (no mapping); SNSError on bad input."""
    root = read_xml(path)
    f = str(path)
    if root.tag == "Simulation":
        return read_asim(root, f)
    if root.tag == "Project" and root.child("Simulation") is not None:
        return read_aproj(root, f)
    raise SNSError.at(
        Loc(f, root.line, root.col),
        f"not an AnimatLab file: the root element is <{root.tag}>",
        "<Simulation> (a standalone simulation, .asim) or <Project> with a <Simulation> (a project, .aproj)",
    )


def import_file(path: str | Path) -> ImportResult:
    """Read and map ``path``; raises SNSError (file:line) for malformed or inconsistent input."""
    proj = read_project(path)
    outs, cov = map_project(proj)
    return ImportResult(proj, outs, cov)


def output_paths(result: ImportResult, out: str | Path) -> list[Path]:
    """Where each module's file goes: ``out`` for a single module; ``out`` with the organism and
    module names appended (``cpg_Organism_1_IntegrateFireSim.yaml``) when there are several."""
    out = Path(out)
    if len(result.outputs) <= 1:
        return [out][: len(result.outputs)]
    paths, seen = [], set()
    for o in result.outputs:
        stem = f"{out.stem}_{sanitise(o.module.organism)}_{sanitise(o.module.name)}"
        p, k = out.with_name(stem + (out.suffix or ".yaml")), 2
        while p in seen:
            p, k = out.with_name(f"{stem}_{k}{out.suffix or '.yaml'}"), k + 1
        seen.add(p)
        paths.append(p)
    return paths


def check_outputs(result: ImportResult) -> None:
    """Validate every network text as ``sns validate`` would (in a temporary directory), so that
    an import never writes a file the project cannot read; SNSError naming the module if not."""
    import tempfile

    from ...elaborate import elaborate

    with tempfile.TemporaryDirectory(prefix="sns-animatlab-") as tmp:
        for k, o in enumerate(result.outputs):
            p = fileio.atomic_write_text(Path(tmp) / f"module{k}.yaml", o.text, "check file")
            try:
                elaborate(p)
            except SNSError as exc:
                raise SNSError.at(
                    o.module.loc,
                    f"the network imported from neural module '{o.module.name}' does not validate "
                    f"(an importer defect; please report it): {exc.diagnostics[0].message}",
                    "a valid network",
                ) from None


def write_outputs(result: ImportResult, out: str | Path, flag: str = "-o") -> list[Path]:
    """Write every module's network file atomically, after checking every target and validating
    every network (:func:`check_outputs`): on any problem nothing is written."""
    paths = output_paths(result, out)
    for p in paths:
        fileio.check_output(p, flag)
    check_outputs(result)
    written = []
    for p, o in zip(paths, result.outputs, strict=True):
        written.append(fileio.atomic_write_text(p, o.text, flag))
    result.coverage.outputs = [str(p) for p in written]
    return written
