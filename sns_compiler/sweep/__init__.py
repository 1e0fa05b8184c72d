"""Parameter sweeps: ``sns sweep`` (see docs/sweeps.md).

:mod:`.spec` parses ``--param NAME=SPEC`` and combines axes into variants, :mod:`.measures`
names the functions of a run that become columns, :mod:`.runner` builds, runs (batched when open
loop, :mod:`sns_compiler.kernel_batched`) and measures the variants locally, in a process pool or
on Dask, :mod:`.table` writes the results atomically, :mod:`.plot` draws a measure against the
parameters, :mod:`.cli` is the command.
"""

from .measures import Measure, Walk, evaluate, parse_measure
from .runner import SweepJob, run_chunk, run_sweep
from .spec import Axis, combine, parse_param, parse_sample, variant_key
from .table import read_table, write_table

__all__ = [
    "Axis",
    "Measure",
    "SweepJob",
    "Walk",
    "combine",
    "evaluate",
    "parse_measure",
    "parse_param",
    "parse_sample",
    "read_table",
    "run_chunk",
    "run_sweep",
    "variant_key",
    "write_table",
]
