"""Build the HTML API reference of ``sns_compiler`` with pdoc (``make docs``).

Run: ``.venv/bin/python tools/api_docs.py [--out DIR] [--strict]`` from the project root (pdoc
comes with the ``docs`` extra: ``pip install -e ".[docs]"``). Writes ``DIR/index.html`` (default
``docs/api/``, not tracked by git), one page per module (``DIR/sns_compiler/units.html``, ...) and
a search index. pdoc documents only the submodules a package's ``__all__`` lists (all of them
when it has none), and ``sns_compiler.__all__`` lists the main classes only; so the package and
every module hidden that way are named to pdoc explicitly, and pdoc walks into the others
(``body``, ``design``) itself. A public module left without a page is reported as a warning.

Docstrings are read as Google style with reStructuredText roles (``:class:`Quantity``` becomes
a link). Modules are imported to be documented, so importing must work: a module that fails to
import, or any warning pdoc gives (an unresolvable link, a bad annotation), is printed, and with
``--strict`` makes the build fail. Pages left in ``DIR`` by an earlier build are removed first
(``DIR/sns_compiler/``, ``sns_compiler.html``, ``index.html``, ``search.js``; nothing else).

Exit status: 0 built; 1 built with warnings under ``--strict``; 2 pdoc not installed or the
output directory not usable.
"""

from __future__ import annotations

import argparse
import ast
import os
import re
import shutil
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from docstring_coverage import PACKAGE, module_name, public_modules  # noqa: E402

DEFAULT_OUT = ROOT / "docs" / "api"
#: template overrides: the side bar of the package page lists its submodules
TEMPLATES = Path(__file__).resolve().parent / "pdoc_templates"


def modules() -> list[str]:
    """Dotted names of every public module of the package, the package itself first."""
    return [module_name(p, PACKAGE) for p in public_modules(PACKAGE)]


def page_of(module: str, out: Path) -> Path:
    """Where pdoc writes the page of ``module`` inside ``out``."""
    return out.joinpath(*module.split(".")).with_suffix(".html")


def build(out: Path) -> tuple[list[str], list[str]]:
    """Render the reference into ``out``; return the modules documented and the warnings.

    Raises ImportError if pdoc is not installed.
    """
    os.environ.setdefault("MPLBACKEND", "Agg")
    import pdoc  # optional extra: imported only here
    import pdoc.render

    import sns_compiler

    pdoc.render.configure(
        docformat="google",
        footer_text=f"sns-compiler {sns_compiler.__version__}",
        show_source=True,
        template_directory=TEMPLATES,
    )
    # pages of modules that no longer exist must not linger: remove what an earlier build wrote
    shutil.rmtree(out / "sns_compiler", ignore_errors=True)
    for name in ("sns_compiler.html", "index.html", "search.js"):
        (out / name).unlink(missing_ok=True)
    names = modules()  # once: files added while pdoc runs are not expected to have a page
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pdoc.pdoc(*(m for m in names if _must_name(m)), output_directory=out)
    found = [str(w.message) for w in caught if not _namedtuple_init_note(str(w.message))]
    found = list(dict.fromkeys(found))  # pdoc repeats a warning once per field or page
    found += [f"module {m} has no page ({page_of(m, out)} not written)"
              for m in names if _in_regular_package(m) and not page_of(m, out).is_file()]
    return names, found


_ANNOTATION = re.compile(r"Error parsing type annotation .* for (?P<cls>[\w.]+)\.__init__\. ")


def _namedtuple_init_note(message: str) -> bool:
    """True for pdoc's warning on the generated ``__init__`` of a NamedTuple.

    With ``from __future__ import annotations`` the field annotations of a NamedTuple are
    strings that pdoc evaluates in the namespace of :mod:`collections`, where ``np`` is not
    defined; the class and its fields are documented correctly all the same.
    """
    m = _ANNOTATION.match(message)
    if not m:
        return False
    module, _, cls = m["cls"].rpartition(".")
    obj = getattr(sys.modules.get(module), cls, None)
    return isinstance(obj, type) and issubclass(obj, tuple) and hasattr(obj, "_fields")


def _must_name(module: str) -> bool:
    """Whether ``module`` must be named to pdoc: the package itself, and every module whose
    package has an ``__all__`` that does not list it (pdoc walks only the submodules that
    ``__all__`` lists, or all of them when there is none)."""
    parts = module.split(".")
    if len(parts) == 1:
        return True
    init = PACKAGE.joinpath(*parts[1:-1]) / "__init__.py"
    exported = _dunder_all(init)
    return exported is not None and parts[-1] not in exported


def _dunder_all(init: Path) -> list[str] | None:
    """The names in a package's literal ``__all__``, or None if it has none."""
    if not init.is_file():
        return None
    for node in ast.parse(init.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets
        ):
            try:
                return [str(x) for x in ast.literal_eval(node.value)]
            except ValueError:
                return []
    return None


def _in_regular_package(module: str) -> bool:
    """True if every package above ``module`` has an ``__init__.py`` (pdoc skips the others)."""
    parts = module.split(".")[1:-1]
    return all((PACKAGE.joinpath(*parts[:i]) / "__init__.py").is_file() for i in range(len(parts) + 1))


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output directory (default docs/api)")
    ap.add_argument("--strict", action="store_true", help="fail (exit 1) if pdoc gives any warning")
    args = ap.parse_args(argv)
    try:
        import pdoc  # noqa: F401
    except ImportError:
        print('api_docs: pdoc is not installed; install the docs extra: pip install -e ".[docs]"',
              file=sys.stderr)
        return 2
    out: Path = args.out
    if out.exists() and not out.is_dir():
        print(f"api_docs: --out {out}: not a directory", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    names, found = build(out)
    for message in found:
        print(f"api_docs: warning: {message}", file=sys.stderr)
    regular = [m for m in names if _in_regular_package(m)]
    n_pages = sum(1 for m in regular if page_of(m, out).is_file())
    skipped = len(names) - len(regular)
    note = f" ({skipped} in directories without __init__.py not documented)" if skipped else ""
    print(f"api_docs: {len(regular)} modules{note}, {n_pages} module pages in {out}; "
          f"open {out / 'index.html'}")
    if found and args.strict:
        print(f"api_docs: {len(found)} warnings (--strict)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
