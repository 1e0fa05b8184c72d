"""Shared helpers of the sweep tests."""

from __future__ import annotations

import pytest


@pytest.fixture
def batch_sizes(monkeypatch) -> list[int]:
    """The number of variants of every BatchedSimulator made during the test, in order (a spy
    on ``sns_compiler.kernel_batched.BatchedSimulator``; the sweep runner looks it up there)."""
    from sns_compiler import kernel_batched

    sizes: list[int] = []
    real = kernel_batched.BatchedSimulator

    class Spy(real):
        def __init__(self, nets, dt=None):
            sizes.append(len(nets))
            super().__init__(nets, dt)

    monkeypatch.setattr(kernel_batched, "BatchedSimulator", Spy)
    return sizes
