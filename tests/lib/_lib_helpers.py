"""Shared helpers for the functional-subnetwork library tests."""

from __future__ import annotations

from pathlib import Path

LIB = Path(__file__).resolve().parents[2] / "networks" / "lib"


def lib(name: str) -> str:
    """Path of a library file by stem, e.g. lib('transmission')."""
    return str(LIB / f"{name}.yaml")
