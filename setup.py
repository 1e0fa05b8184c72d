"""Build step of the wheel: copy the shipped data trees into the package (see pyproject.toml).

The repository keeps the subnetwork library, the walking network and the SimRoach2 body at the
top level (``networks/``, ``bodies/``), where users and the tools edit them. A wheel must carry
them inside the package to be found after ``pip install`` (``sns_compiler.resources``), so
``build_py`` copies them to ``<build>/sns_compiler/data/`` with the same relative layout. An
editable install reads the checkout directly and needs no copy.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
#: (source directory, file globs) copied to sns_compiler/data/<source directory>
DATA_TREES = (
    ("networks/lib", ("*.yaml",)),
    ("networks/simroach2", ("*.yaml", "generated/*.yaml")),
    ("bodies/simroach2", ("*.yaml", "*.urdf", "*.obj", "*.stl", "meshes/*", "generated/*.yaml", "README.md")),
)


class build_py_with_data(build_py):
    """``build_py`` plus the data trees of :data:`DATA_TREES`."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        target = Path(self.build_lib) / "sns_compiler" / "data"
        for src, globs in DATA_TREES:
            for pattern in globs:
                for f in sorted((HERE / src).glob(pattern)):
                    if f.is_file():
                        dest = target / src / f.relative_to(HERE / src)
                        dest.parent.mkdir(parents=True, exist_ok=True)
                        shutil.copyfile(f, dest)


setup(cmdclass={"build_py": build_py_with_data})
