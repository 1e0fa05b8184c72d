"""The API reference and the docstring coverage of the public API (issue 10, point 6).

* ``tools/docstring_coverage.py`` is checked on a small package written here, whose counts are
  known by hand, then run on ``sns_compiler``; one test per public module asserts that the module
  has no public definition without a docstring (its failure message lists the names).
* ``tools/api_docs.py`` (``make docs``) builds the pdoc reference into a temporary directory; the
  pages must hold the modules' own docstrings and the package page must link every submodule.
  Skipped when pdoc (the ``docs`` extra) is not installed.
"""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TOOLS = ROOT / "tools"


def _load_tool(name: str):
    spec = importlib.util.spec_from_file_location(name, TOOLS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


cov = _load_tool("docstring_coverage")

SAMPLE = {
    "__init__.py": '"""The sample package."""\n',
    "alpha.py": '''
from typing import overload


def documented() -> None:
    """Does something."""


def undocumented() -> None:
    pass


def blank() -> None:
    """   """


def _private() -> None:
    pass


def load_all() -> None:
    """Load all."""


@overload
def over(x: int) -> int: ...
@overload
def over(x: str) -> str: ...
def over(x):
    """The implementation carries the docstring."""
    return x


def outer() -> None:
    """Nested functions are not API."""

    def inner() -> None:
        pass


class Thing:
    """Something with a size."""

    def method(self) -> None:
        pass

    def _helper(self) -> None:
        pass

    def __len__(self) -> int:
        return 0

    @property
    def size(self) -> int:
        """Its size."""
        return 0

    @size.setter
    def size(self, value: int) -> None:
        pass

    class Inner:
        def deep(self) -> None:
            """Goes one level further down."""


class _Hidden:
    def visible_name(self) -> None:
        pass
''',
    "beta.py": "X = 1\n",
    "_private_mod.py": "def f():\n    pass\n",
}


@pytest.fixture
def sample(tmp_path: Path) -> Path:
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    for name, text in SAMPLE.items():
        (pkg / name).write_text(text)
    return pkg


def test_coverage_counts_a_package_known_by_hand(sample: Path) -> None:
    files = {f.module: f for f in cov.coverage(sample, sample.parent)}
    assert sorted(files) == ["pkg", "pkg.alpha", "pkg.beta"]  # _private_mod.py is not public
    assert (files["pkg"].total, files["pkg"].missing) == (1, [])
    # alpha: module, documented, undocumented, blank, load_all, over (once), outer, Thing,
    # Thing.method, Thing.size (once), Thing.Inner, Thing.Inner.deep = 12; _private, inner,
    # _helper, __len__, the setter, the overload stubs and everything in _Hidden are not counted.
    # "Load all." only repeats the name of load_all: missing.
    alpha = files["pkg.alpha"]
    assert alpha.total == 12
    assert alpha.missing == ["<module>", "undocumented", "blank", "load_all", "Thing.method", "Thing.Inner"]
    assert alpha.documented == 6
    assert (files["pkg.beta"].total, files["pkg.beta"].missing) == (1, ["<module>"])
    assert cov.summary(list(files.values())) == {"files": 3, "total": 14, "documented": 7, "missing": 7}


@pytest.mark.parametrize(
    ("name", "doc", "repeats"),
    [
        ("load", "Load.", True),
        ("GaitSummary", "A gait summary.", True),
        ("to_u", "To u", True),
        ("load", "Load a network file.", False),
        ("GaitSummary", "Gait measures over one window.", False),
        ("load", None, False),
    ],
)
def test_repeats_name(name: str, doc: str | None, repeats: bool) -> None:
    assert cov.repeats_name(name, doc) is repeats


def test_coverage_cli_reports_and_checks() -> None:
    tool = str(TOOLS / "docstring_coverage.py")
    run = subprocess.run([sys.executable, tool, "--json", "--all"], capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    files = cov.coverage()
    assert data["summary"] == cov.summary(files)
    assert [f["path"] for f in data["files"]] == [f.path for f in files]
    assert "sns_compiler/units.py" in {f["path"] for f in data["files"]}
    text = subprocess.run([sys.executable, tool], capture_output=True, text=True, cwd=ROOT)
    s = data["summary"]
    assert re.search(rf"total: {s['total']} public .* {s['missing']} without a docstring", text.stdout)
    check = subprocess.run([sys.executable, tool, "--check"], capture_output=True, text=True, cwd=ROOT)
    assert check.returncode == (1 if s["missing"] else 0)


@pytest.mark.parametrize(
    "path", cov.public_modules(), ids=lambda p: cov.module_name(p)
)
def test_module_has_docstrings(path: Path) -> None:
    """Every public module, class, function and method has a docstring."""
    found = cov.file_coverage(path)
    assert not found.missing, (
        f"{found.path}: {len(found.missing)} of {found.total} public definitions have no docstring: "
        + ", ".join(found.missing)
    )


# -- the API reference ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, subprocess.CompletedProcess]:
    pytest.importorskip("pdoc", reason="pdoc (the docs extra) is not installed")
    out = tmp_path_factory.mktemp("api")
    run = subprocess.run(
        [sys.executable, str(TOOLS / "api_docs.py"), "--out", str(out)],
        capture_output=True, text=True, cwd=ROOT,
    )
    return out, run


def _text(html: str) -> str:
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", html))


@pytest.mark.slow
def test_api_reference_builds(built) -> None:
    out, run = built
    assert run.returncode == 0, run.stderr
    assert (out / "index.html").is_file() and (out / "search.js").is_file()
    m = re.search(r"api_docs: (\d+) modules.*, (\d+) module pages", run.stdout)
    assert m and m[1] == m[2], run.stdout  # one page per module
    import sns_compiler.units as units

    page = (out / "sns_compiler" / "units.html").read_text(encoding="utf-8")
    # the rendered docstrings only (the page also shows the source, docstrings included)
    rendered = re.findall(r'<div class="docstring">(.*?)</div>', page, flags=re.S)
    text = _text(" ".join(rendered))
    assert units.__doc__.splitlines()[0] in text  # the module's own docstring
    assert units.Quantity.__doc__.splitlines()[0] in text  # a class's
    assert '<a href="#Quantity">Quantity</a>' in rendered[0]  # a :class: role became a link
    assert 'id="Quantity.to"' in page  # a method has its own anchor
    # the package page links every direct submodule in its side bar
    top = (out / "sns_compiler.html").read_text(encoding="utf-8")
    for name in ("units", "simulator", "body", "design"):
        assert f'href="sns_compiler/{name}.html"' in top
    assert (out / "sns_compiler" / "design" / "posture.html").is_file()


@pytest.mark.slow
def test_api_reference_has_no_warnings(built) -> None:
    """pdoc's warnings (a module that fails to import, a missing page, a bad annotation)."""
    _, run = built
    warnings = [line for line in run.stderr.splitlines() if line.startswith("api_docs: warning:")]
    assert not warnings, "\n".join(warnings)


# -- docs/index.md -------------------------------------------------------------------------------

DOCS = ROOT / "docs"


def _index_links() -> list[str]:
    text = (DOCS / "index.md").read_text(encoding="utf-8")
    return re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)


def test_index_lists_every_page() -> None:
    """A page added to docs/ without a line in the map would be found by nobody."""
    linked = {Path(link).name for link in _index_links() if not link.startswith("..")}
    pages = {p.name for p in DOCS.glob("*.md")} - {"index.md"}
    assert pages, "docs/ has no pages"
    assert not pages - linked, f"docs/index.md does not list {sorted(pages - linked)}"


def test_index_links_resolve() -> None:
    links = _index_links()
    assert "language.md" in links  # the parser finds the links at all
    missing = [link for link in links if not (DOCS / link).exists()]
    assert not missing, f"docs/index.md links to missing files: {missing}"
