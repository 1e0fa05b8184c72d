"""PyBullet, imported without its build banner: every body module takes ``pb`` from here.

PyBullet's C extension prints ``pybullet build time: <date>`` from its module initialisation,
straight to the process's file descriptors (C stdio, not ``sys.stdout``/``sys.stderr``), so
neither Python's stream redirection nor ``-q`` reaches it; every body command printed it. The
import therefore runs once with descriptors 1 and 2 pointed at the null device, C stdio flushed
before they are restored (a buffered banner would otherwise surface later). Python's own
exceptions are unaffected (they are raised, not printed), so a broken PyBullet install is
still reported.
"""

from __future__ import annotations

import os
import sys
from types import ModuleType


def _flush_c_stdio() -> None:
    """Flush C's stdio buffers (the banner may sit in a full buffer when fd 1 is a pipe)."""
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # no C library handle (e.g. some Windows builds)
        pass


def import_quietly() -> ModuleType:
    """``import pybullet`` with file descriptors 1 and 2 silenced during the import only."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, ValueError, OSError):
            pass
    saved: list[tuple[int, int]] = []
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in (1, 2):
            try:
                saved.append((fd, os.dup(fd)))
            except OSError:  # descriptor closed: nothing to silence
                continue
            os.dup2(null, fd)
        import pybullet
    finally:
        _flush_c_stdio()
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(null)
    return pybullet


pb = import_quietly()
"""The ``pybullet`` module, imported once without its banner."""
