"""Where the shipped data lives: the subnetwork library, the walking network and the bodies.

The repository keeps them at the top level (``networks/lib``, ``networks/simroach2``,
``bodies/simroach2``). A wheel carries copies of the same trees inside the package, under
``sns_compiler/data/`` with the same relative layout (``data/networks/lib``,
``data/networks/simroach2``, ``data/bodies/simroach2``), so that relative imports between them
(``../lib/cpg.yaml``) and a mapping's ``body: simroach2.urdf`` resolve the same way in both. The
copy is made by the build step in ``setup.py`` (see the comment in ``pyproject.toml``).

:func:`data_root` finds them through :mod:`importlib.resources`: the installed package's
``data`` directory when it exists (a normal install), else the checkout the package was imported
from (an editable install or a plain ``PYTHONPATH``).
"""

from __future__ import annotations

import os
from functools import lru_cache
from importlib import resources
from pathlib import Path

from .errors import Loc, SNSError

WALKING_NETWORK = Path("networks") / "simroach2" / "simroach2.yaml"
"""The shipped walking network, relative to :func:`data_root`."""


@lru_cache(maxsize=1)
def data_root() -> Path:
    """The directory that holds ``networks/`` and ``bodies/`` (installed data or the checkout)."""
    pkg = resources.files("sns_compiler")
    shipped = pkg / "data"
    if shipped.is_dir() and (shipped / "networks" / "lib").is_dir():
        return Path(os.fspath(shipped))  # a wheel is unpacked on disk: a real directory
    checkout = Path(os.fspath(pkg)).resolve().parent
    return checkout


def is_installed_data(path: str | Path) -> bool:
    """Whether ``path`` lies in the data shipped inside the installed package (``sns_compiler/
    data``, a normal install), which commands must read but never write."""
    shipped = Path(os.fspath(resources.files("sns_compiler") / "data")).resolve()
    try:
        Path(path).resolve().relative_to(shipped)
    except ValueError:
        return False
    return True


def library_dir() -> Path:
    """The functional-subnetwork library (``networks/lib``)."""
    return data_root() / "networks" / "lib"


def walking_network() -> Path:
    """The SimRoach2 walking network file (``networks/simroach2/simroach2.yaml`` under
    :func:`data_root`), the default of ``sns walk``."""
    return data_root() / WALKING_NETWORK


def body_names() -> list[str]:
    """Names of the shipped bodies: directories ``bodies/NAME`` holding ``NAME.yaml``."""
    root = data_root() / "bodies"
    if not root.is_dir():
        return []
    return sorted(p.name for p in root.iterdir() if (p / f"{p.name}.yaml").is_file())


def body_mapping(name: str) -> Path:
    """The mapping file of the shipped body ``name`` (``bodies/NAME/NAME.yaml``)."""
    return data_root() / "bodies" / name / f"{name}.yaml"


def resolve_body(text: str, flag: str = "--body") -> Path:
    """A ``--body`` value: a path to a mapping file, or the name of a shipped body.

    An existing file, or anything with a directory separator or a ``.yaml``/``.yml`` suffix, is a
    path (its own errors are reported where it is read); any other text is a body name.

    Args:
        text: the value as given, e.g. ``simroach2`` or ``bodies/simroach2/simroach2.yaml``.
        flag: the flag, where an error is reported.

    Returns:
        The mapping file's path (not checked for existence when ``text`` is a path).

    Raises:
        SNSError: an unknown body name (the message lists the shipped ones, with a suggestion).
    """
    p = Path(text)
    if p.exists() or os.sep in text or "/" in text or p.suffix.lower() in (".yaml", ".yml"):
        return p
    if text in body_names():
        return body_mapping(text)
    from .errors import did_you_mean

    names = body_names()
    raise SNSError.at(
        Loc(flag),
        f"{flag} {text!r}: neither a mapping file nor a shipped body{did_you_mean(text, names)}",
        "a mapping YAML path or one of: " + (", ".join(names) or "(no bodies shipped)"),
    )
