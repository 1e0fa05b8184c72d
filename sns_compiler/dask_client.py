"""Connecting to an existing Dask cluster (``--scheduler tcp://host:port``), shared by the
commands that spread work over one (``sns design tune``, ``sns sweep``)."""

from __future__ import annotations

from typing import Any

from .errors import SNSError


def connect(scheduler: str) -> Any:
    """A ``distributed.Client`` of the scheduler at ``scheduler`` (10 s to connect).

    Raises:
        SNSError: dask.distributed is not installed, or the scheduler cannot be reached (the
            message names the address and the reason).
    """
    try:
        from distributed import Client
    except ImportError:
        raise SNSError.at(
            None,
            "--scheduler needs dask.distributed, which is not installed",
            "pip install 'sns-compiler[dask]' (or dask[distributed])",
        ) from None
    try:
        return Client(scheduler, timeout=10)
    except Exception as exc:  # noqa: BLE001 - any failure to connect is the user's address
        raise SNSError.at(
            None,
            f"--scheduler {scheduler}: cannot connect ({exc})",
            "the address of a running Dask scheduler, tcp://host:port",
        ) from None
