"""Which parts of the public API of ``sns_compiler`` have no docstring.

Run: ``.venv/bin/python tools/docstring_coverage.py [--check] [--all] [--json]`` from the project
root. The source is read with :mod:`ast`, never imported (no PyBullet start-up, no numba
compilation, works while a module is half-edited), so what is counted is what a reader of the
source sees:

* every module of the package (``__init__.py`` included, files whose name starts with ``_``
  excluded): its module docstring;
* every class defined at module level whose name does not start with ``_``, and every class
  nested in such a class;
* every function defined at module level and every method of a counted class whose name does not
  start with ``_`` (so dunder methods are not counted). Properties count once: their setter and
  deleter, and ``typing.overload`` stubs, are not counted. Functions nested in functions are not
  API and are not counted.

A docstring that is empty or only whitespace counts as missing, and so does one that only
repeats the name (a function ``load`` documented as "Load.", see :func:`repeats_name`). A method
that overrides a documented one of a base class is still counted as missing: the source does not
say what it does.

Prints, per file with something missing, the qualified names without a docstring, then one line
of totals. ``--all`` also lists the files with nothing missing; ``--json`` prints the same as
one JSON object instead. Exit status: 0; with ``--check``, 1 if anything is missing.
"""

from __future__ import annotations

import argparse
import ast
import json
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "sns_compiler"


@dataclass
class FileCoverage:
    """The public definitions of one source file: how many, and which have no docstring."""

    path: str  #: relative to the project root, with ``/`` separators
    module: str  #: dotted module name, e.g. ``sns_compiler.design.posture``
    total: int = 0
    missing: list[str] = field(default_factory=list)  #: qualified names; ``<module>`` for the module

    @property
    def documented(self) -> int:
        """The number of counted definitions that have a docstring."""
        return self.total - len(self.missing)


def _has_doc(node: ast.AST) -> bool:
    doc = ast.get_docstring(node, clean=False)  # type: ignore[arg-type]
    return doc is not None and doc.strip() != ""


def _words(text: str) -> list[str]:
    """Lower-case words of an identifier or a sentence: ``GaitSummary``, ``gait_summary`` and
    "Gait summary." all give ``["gait", "summary"]``."""
    text = re.sub(r"([a-z0-9])([A-Z])", r"\1 \2", text)
    return [w for w in re.split(r"[^0-9A-Za-z]+", text.lower()) if w]


def repeats_name(name: str, doc: str | None) -> bool:
    """True if the docstring says nothing but the name: its words are the name's words, in order,
    perhaps after "the", "a" or "an" (a function ``load`` documented as "Load." is not documented)."""
    if not doc:
        return False
    words = [w for w in _words(doc) if w not in ("the", "a", "an")]
    return words == _words(name)


def _documented(node: ast.AST, name: str) -> bool:
    return _has_doc(node) and not repeats_name(name, ast.get_docstring(node))  # type: ignore[arg-type]


def _decorator_names(node: ast.FunctionDef | ast.AsyncFunctionDef) -> list[str]:
    names = []
    for dec in node.decorator_list:
        target = dec.func if isinstance(dec, ast.Call) else dec
        if isinstance(target, ast.Attribute):
            names.append(target.attr)
        elif isinstance(target, ast.Name):
            names.append(target.id)
    return names


def _skip_function(node: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """Overload stubs and the setter/deleter of a property are not separate API items."""
    decs = _decorator_names(node)
    return "overload" in decs or "setter" in decs or "deleter" in decs


def _visit_body(body: list[ast.stmt], prefix: str, cov: FileCoverage) -> None:
    for node in body:
        if isinstance(node, ast.ClassDef):
            if node.name.startswith("_"):
                continue
            cov.total += 1
            if not _documented(node, node.name):
                cov.missing.append(prefix + node.name)
            _visit_body(node.body, prefix + node.name + ".", cov)
        elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            if node.name.startswith("_") or _skip_function(node):
                continue
            cov.total += 1
            if not _documented(node, node.name):
                cov.missing.append(prefix + node.name)
        elif isinstance(node, ast.If | ast.Try):
            # definitions under ``if TYPE_CHECKING:`` / ``try: ... except ImportError:``
            for block in _blocks(node):
                _visit_body(block, prefix, cov)


def _blocks(node: ast.If | ast.Try) -> list[list[ast.stmt]]:
    if isinstance(node, ast.If):
        return [node.body, node.orelse]
    return [node.body, *(h.body for h in node.handlers), node.orelse, node.finalbody]


def module_name(path: Path, package: Path = PACKAGE) -> str:
    """The dotted module name of a source file inside ``package``."""
    rel = path.relative_to(package.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def is_public_module(path: Path, package: Path = PACKAGE) -> bool:
    """False for a file or package directory inside ``package`` whose name starts with ``_``."""
    rel = path.relative_to(package)
    return not any(part.startswith("_") and part != "__init__.py" for part in rel.parts)


def public_modules(package: Path = PACKAGE) -> list[Path]:
    """The public ``.py`` files of ``package``, sorted by path."""
    return sorted(p for p in package.rglob("*.py") if is_public_module(p, package))


def file_coverage(path: Path, root: Path = ROOT, package: Path = PACKAGE) -> FileCoverage:
    """Count the public definitions of one file and list those without a docstring.

    Raises SyntaxError if the file does not parse.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    cov = FileCoverage(path=path.relative_to(root).as_posix(), module=module_name(path, package))
    cov.total += 1
    if not _has_doc(tree):
        cov.missing.append("<module>")
    _visit_body(tree.body, "", cov)
    return cov


def coverage(package: Path = PACKAGE, root: Path = ROOT) -> list[FileCoverage]:
    """:func:`file_coverage` of every public module of ``package``, sorted by path."""
    return [file_coverage(p, root, package) for p in public_modules(package)]


def summary(files: list[FileCoverage]) -> dict[str, int]:
    """Totals over files: counted definitions, documented, missing."""
    total = sum(f.total for f in files)
    missing = sum(len(f.missing) for f in files)
    return {"files": len(files), "total": total, "documented": total - missing, "missing": missing}


def _report(files: list[FileCoverage], show_all: bool) -> str:
    lines = []
    for f in files:
        if f.missing:
            lines.append(f"{f.path}: {len(f.missing)} of {f.total} without a docstring")
            lines.extend(f"    {name}" for name in f.missing)
        elif show_all:
            lines.append(f"{f.path}: all {f.total} documented")
    s = summary(files)
    with_missing = sum(1 for f in files if f.missing)
    pct = 100.0 * s["documented"] / s["total"] if s["total"] else 100.0
    lines.append(
        f"total: {s['total']} public modules, classes, functions and methods in {s['files']} files; "
        f"{s['documented']} documented ({pct:.1f}%), {s['missing']} without a docstring "
        f"in {with_missing} files"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if any definition lacks a docstring")
    ap.add_argument("--all", action="store_true", help="also list files with nothing missing")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    files = coverage()
    if args.json:
        out = {
            "summary": summary(files),
            "files": [
                {"path": f.path, "module": f.module, "total": f.total, "missing": f.missing}
                for f in files
                if f.missing or args.all
            ],
        }
        print(json.dumps(out, indent=1))
    else:
        print(_report(files, args.all))
    if args.check and any(f.missing for f in files):
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
