"""Shared helpers of the body tests."""

from __future__ import annotations

from pathlib import Path

import pytest

MAPPING = Path(__file__).resolve().parents[2] / "bodies" / "simroach2" / "simroach2.yaml"


@pytest.fixture
def pybullet_mapping_text() -> str:
    """The shipped mapping's text on PyBullet: absolute paths, without its ``engine: mujoco``
    line and ``mujoco`` section (so the schema's default engine), two engine substeps (what
    PyBullet needs at 0.5 ms)."""
    base = MAPPING.parent
    lines = [ln for ln in MAPPING.read_text().splitlines()
             if ln.strip() != "engine: mujoco" and not ln.startswith("mujoco:")]
    text = "\n".join(lines).replace("engine_substeps: 1", "engine_substeps: 2") + "\n"
    text = text.replace("body: simroach2.urdf", f"body: {base / 'simroach2.urdf'}")
    return text.replace("import: generated/params.yaml", f"import: {base / 'generated' / 'params.yaml'}")
