"""sns-compiler: declarative synthetic nervous systems.

Pipeline, each stage a module: load (:mod:`.loader`) → validate (:mod:`.models`) → flatten to a
graph (:mod:`.elaborate`, :mod:`.graph`) → compile to arrays (:mod:`.compiler`) → run
(:mod:`.simulator`, :mod:`.kernel`). Units inside: mV, nA, µS, nF, ms.
"""

from __future__ import annotations

from pathlib import Path

from .compiler import CompiledNetwork, compile_graph
from .elaborate import elaborate
from .errors import SNSError
from .graph import NetworkGraph
from .simulator import Recording, Simulator

__all__ = [
    "CompiledNetwork",
    "NetworkGraph",
    "Recording",
    "SNSError",
    "Simulator",
    "compile_file",
    "compile_graph",
    "load_graph",
    "run_file",
]
__version__ = "0.1.0"


def load_graph(path: str | Path, params: dict[str, str] | None = None) -> NetworkGraph:
    """Load, validate and flatten a network file (with its imports)."""
    return elaborate(path, params)


def compile_file(path: str | Path, params: dict[str, str] | None = None) -> CompiledNetwork:
    """Load a network file, or a compiled .snsc, and return the compiled network."""
    if str(path).endswith(".snsc"):
        return CompiledNetwork.load(path)
    return compile_graph(elaborate(path, params))


def run_file(
    path: str | Path,
    duration: float,
    record: list[str] | None = None,
    dt: float | None = None,
    params: dict[str, str] | None = None,
) -> Recording:
    """Compile and run a network file for ``duration`` ms."""
    net = compile_file(path, params)
    return Simulator(net, dt).run(duration, record)
