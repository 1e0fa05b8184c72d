"""sns-compiler: declarative synthetic nervous systems.

A network is written in YAML (the language: ``docs/language.md``; the equations:
``docs/equations.md``) and goes through one module per stage: read with positions
(:mod:`.yamlio`) and validated against the file format (:mod:`.models`, :mod:`.validation`) by
:mod:`.loader`; templates instantiated, quantities and design rules (:mod:`.rules`, in
:mod:`.expr` expressions) evaluated and the whole flattened into a :class:`NetworkGraph` by
:mod:`.elaborate` and :mod:`.graph`; compiled to plain arrays, a :class:`CompiledNetwork`, by
:mod:`.compiler`; stepped by the :class:`Simulator` (:mod:`.simulator`) with the numba kernels of
:mod:`.kernel`, which returns a :class:`Recording`.

Quantities carry units in files (``"5 nF"``, :mod:`.units`) and are plain floats in canonical
units inside: mV, nA, µS, nF, ms. Every problem with an input is an :class:`SNSError` that names
the file, line and column (:mod:`.errors`); files are read and written through :mod:`.fileio`.

The functions here are the shortest path from a file to a run:

```python
import sns_compiler as sns
rec = sns.run_file("networks/examples/half_center.yaml", duration=500.0)  # ms
rec.V  # membrane potentials (mV), one column per recorded neuron
```

Beyond the open-loop pipeline: :mod:`.body` binds a network to a body on MuJoCo or PyBullet (closed loop),
:mod:`.design` derives a body's muscle and controller parameters, :mod:`.testing` is a harness
for subnetwork templates, :mod:`.cli` is the ``sns`` command (``docs/`` has a page per
subject; ``docs/index.md`` says which to read first).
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
    """Load, validate and flatten a network file (with its imports).

    ``params`` overrides the file's ``params:`` by name, each value a quantity string
    (``{"delta": "0.1 mV"}``). Raises SNSError on any problem in the file or its imports.
    """
    return elaborate(path, params)


def compile_file(path: str | Path, params: dict[str, str] | None = None) -> CompiledNetwork:
    """Load a network file, or a compiled .snsc, and return the compiled network.

    ``params`` (ignored for a .snsc) overrides the network's parameters as in
    :func:`load_graph`. Raises SNSError on any problem in the file.
    """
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
    """Compile and run a network file for ``duration`` ms.

    Args:
        path: a network YAML or a compiled .snsc.
        duration: simulated time (ms).
        record: the neurons to record (names or patterns); by default what the file records
            (every neuron if it names none).
        dt: the time step (ms); by default the file's.
        params: parameter overrides, as in :func:`load_graph`.

    Returns:
        The :class:`Recording` of the run (times in ms, potentials in mV).

    Raises:
        SNSError: a problem in the file, or a pattern in ``record`` that matches no neuron.
    """
    net = compile_file(path, params)
    return Simulator(net, dt).run(duration, record)
