"""The seed of a random connection pattern."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..models import RandomPattern
from .results import Frame

if TYPE_CHECKING:
    from .core import Elaborator


def random_seed(el: Elaborator, frame: Frame, path: tuple, r: RandomPattern) -> int | None:
    """The seed of one random pattern (None after an error)."""
    return 0 if r.seed is None else int(r.seed)  # type: ignore[arg-type]
