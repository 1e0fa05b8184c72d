"""One boxed argument for the kernel's closed-loop calls.

A closed loop calls the kernel for a few steps at a time (5 neural steps of 0.1 ms per 0.5 ms
physics step). numba unboxes every array of the argument bundles at each call, about 40 ns an
array; the kernel reads about 40 of them, so the unboxing alone cost ~1.7 µs a call, a third of
the call's 5 steps on a walking-sized network. A :class:`KernelBox` is a numba structref that
holds the network's arrays and the state (references to the same buffers, not copies): it unboxes
as one pointer (~0.2 µs), and :func:`run_boxed` hands its bundles and the call's inputs to
:func:`sns_compiler.kernel.run_steps` unchanged, so the results are those of a direct call. The
serial :class:`~sns_compiler.simulator.Simulator` makes every call through it, so that the kernel
is compiled (and cached on disk) once, inside :func:`run_boxed`, not also on its own.

A box is made once per simulator (:func:`make_box`) and made again whenever a bundle is replaced
(``Simulator.reload_arrays``): writing into the arrays is seen through it, replacing them is not.
"""

from __future__ import annotations

from numba import njit
from numba.core import types
from numba.experimental import structref

from .kernel import run_steps


@structref.register
class _KernelBoxType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(t)) for name, t in fields)


class KernelBox(structref.StructRefProxy):
    """The kernel's bundles ``NetArrays`` and ``StateArrays`` as one object."""


structref.define_proxy(KernelBox, _KernelBoxType, ["net", "state"])


@njit(cache=True)
def make_box(net, state):  # pragma: no cover - compiled
    """A :class:`KernelBox` over the given bundles (their arrays are shared, not copied)."""
    return KernelBox(net, state)


@njit(cache=True, nogil=True)
def run_boxed(n_steps, dt, box, inputs, rec_every, phase):  # pragma: no cover - compiled
    """``run_steps(n_steps, dt, box.net, box.state, inputs, rec_every, phase)``."""
    return run_steps(n_steps, dt, box.net, box.state, inputs, rec_every, phase)
