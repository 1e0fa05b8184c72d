"""Seeds of random connection patterns, per instance (as Nengo's ``seed_network`` does).

A random pattern without ``seed`` draws from a stream derived from the root file's ``seed``
(default 0), the instance path of the body it is written in and the statement's index in that
body: ``SeedSequence(root_seed, spawn_key=(sha256(path) as four 32-bit words..., index))``. So
every instance of a template is wired differently, the same file always gives the same arrays,
and changing the root seed redraws every unseeded pattern. An explicit ``seed`` (an integer, or an
expression over the body's parameters, e.g. a template parameter) is used as given: instances
that give the same seed get the same wiring.
"""

from __future__ import annotations

import hashlib
from typing import TYPE_CHECKING

import numpy as np

from ..models import RandomPattern
from .results import Frame, Raw

if TYPE_CHECKING:
    from .core import Elaborator

#: seeds from expressions are floats: integers are exact below 2^53
MAX_EXPR_SEED = 2**53
"""Seeds given by expressions must be below this (they are floats: integers are exact below 2^53)."""


def derived_seed(root_seed: int, instance: str, index: int) -> np.random.SeedSequence:
    """The seed material of the unseeded random pattern ``index`` of the body of ``instance``."""
    digest = hashlib.sha256(instance.encode("utf-8")).digest()
    words = tuple(int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4))
    return np.random.SeedSequence(root_seed, spawn_key=(*words, index))


def random_seed(
    el: Elaborator, frame: Frame, path: tuple, r: RandomPattern
) -> int | np.random.SeedSequence | None:
    """The seed of one random pattern at ``path`` (statement path in its body); None after an
    error (reported)."""
    if r.seed is None:
        return derived_seed(el.root.model.seed, frame.instance, int(path[-1]))
    if isinstance(r.seed, int):
        return r.seed
    raw = Raw(r.seed, frame.src, path + ("pattern", "random", "seed"))

    def evaluate() -> int | None:
        v = el.quantity(raw, "dimensionless", el.env_of(raw, frame), frame.chain, "seed")
        if v is None:
            return None
        if not (v == int(v) and 0 <= v < MAX_EXPR_SEED):
            el.errors.add(
                raw.loc,
                f"'seed' must be a whole number from 0 to 2^53, found {v:g}",
                "an integer seed, or a parameter holding one",
                frame.chain,
            )
            return None
        return int(v)

    seed = evaluate()
    if seed is not None:
        el.seed_steps.append((evaluate, seed))
    return seed
