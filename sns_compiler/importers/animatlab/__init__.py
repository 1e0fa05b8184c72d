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
    """What :func:`import_file` returns: the parsed file, one network file per neural module,
    and the coverage report.

    Attributes:
        project: the file in AnimatLab's own terms (:class:`model.Project`, AnimatLab's units).
        outputs: one network file (YAML text, the project's units) per imported neural module.
        coverage: what was and was not imported, and why.
    """

    project: Project
    outputs: list[ModuleOutput]
    coverage: Coverage


def read_project(path: str | Path) -> Project:
    """Parse an AnimatLab file into the element model, without mapping it.

    Args:
        path: a standalone simulation (``.asim``, root ``<Simulation>``) or a GUI project
            (``.aproj``, root ``<Project>`` holding a ``<Simulation>``); the root element
            decides, not the extension.

    Returns:
        The :class:`model.Project`, in the units AnimatLab's simulator works in.

    Raises:
        SNSError: at its file position, for a file that cannot be read, malformed or unsafe
            XML (entity declarations, external entities), another root element, or missing or
            malformed elements.
    """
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
    """Read and map an AnimatLab file; nothing is written.

    Args:
        path: the ``.aproj`` or ``.asim`` file.

    Returns:
        The :class:`ImportResult`: the parsed file, one network text per IntegrateFireSim
        module, and the coverage report.

    Raises:
        SNSError: at the file and line, for malformed or inconsistent input (as
            :func:`read_project`; also dangling IDs, and values AnimatLab's simulator cannot run).
    """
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
    an import never writes a file the project cannot read.

    Raises:
        SNSError: at the neural module whose network does not validate (an importer defect).
    """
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
    every network (:func:`check_outputs`): on any problem nothing is written.

    Args:
        result: the import.
        out: the output file; with several modules, the names of :func:`output_paths`.
        flag: the flag that named ``out``, for the messages.

    Returns:
        The files written (also recorded in ``result.coverage.outputs``).

    Raises:
        SNSError: a target that cannot be written, or a network that does not validate.
    """
    paths = output_paths(result, out)
    for p in paths:
        fileio.check_output(p, flag)
    check_outputs(result)
    written = []
    for p, o in zip(paths, result.outputs, strict=True):
        written.append(fileio.atomic_write_text(p, o.text, flag))
    result.coverage.outputs = [str(p) for p in written]
    return written
