"""The coverage report of an import: per element kind, what was mapped and what was not."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .model import Element

#: the order of kinds in the printed table
KIND_ORDER = (
    "neural module",
    "neuron",
    "neuron feature",
    "synapse type",
    "synapse",
    "stimulus",
    "chart column",
    "adapter",
    "external synapse",
    "body",
    "joint",
    "muscle",
    "stretch receptor",
)


@dataclass
class Unmapped:
    """One element that was not imported, with the reason."""

    element: Element
    reason: str

    def as_dict(self) -> dict[str, Any]:
        """JSON form: name, ID, line and reason."""
        e = self.element
        return {"name": e.name, "id": e.id, "line": e.loc.line, "reason": self.reason}


@dataclass
class Coverage:
    """Counts of mapped elements and the list of unmapped ones, per kind; notes on approximations."""

    file: str
    mapped: dict[str, int] = field(default_factory=dict)
    unmapped: dict[str, list[Unmapped]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    outputs: list[str] = field(default_factory=list)

    @staticmethod
    def _base(kind: str) -> str:
        return kind.split(" (", 1)[0]

    def ok(self, kind: str, n: int = 1) -> None:
        """Count ``n`` mapped elements of ``kind``."""
        k = self._base(kind)
        self.mapped[k] = self.mapped.get(k, 0) + n
        self.unmapped.setdefault(k, [])

    def miss(self, element: Element, reason: str, kind: str | None = None) -> None:
        """Record ``element`` as not imported, with ``reason``."""
        k = self._base(kind or element.kind)
        self.unmapped.setdefault(k, []).append(Unmapped(element, reason))
        self.mapped.setdefault(k, 0)

    @property
    def n_unmapped(self) -> int:
        """How many elements were not imported."""
        return sum(len(v) for v in self.unmapped.values())

    def kinds(self) -> list[str]:
        """Kinds present, in table order."""
        present = set(self.mapped) | set(self.unmapped)
        return [k for k in KIND_ORDER if k in present] + sorted(present - set(KIND_ORDER))

    def as_dict(self) -> dict[str, Any]:
        """JSON form of the whole report."""
        return {
            "file": self.file,
            "outputs": self.outputs,
            "kinds": {
                k: {
                    "mapped": self.mapped.get(k, 0),
                    "unmapped": [u.as_dict() for u in self.unmapped.get(k, [])],
                }
                for k in self.kinds()
            },
            "unmapped_total": self.n_unmapped,
            "notes": self.notes,
        }

    def table(self) -> str:
        """The printed report: one row per kind, then each unmapped element, then the notes."""
        lines = [f"coverage of {self.file}"]
        lines.append(f"  {'element':<18} {'mapped':>7} {'not':>5}")
        for k in self.kinds():
            lines.append(f"  {k:<18} {self.mapped.get(k, 0):>7} {len(self.unmapped.get(k, [])):>5}")
        for k in self.kinds():
            for u in self.unmapped.get(k, []):
                e = u.element
                where = f"line {e.loc.line}" if e.loc.line else ""
                lines.append(f"  not imported: {k} {e.label()} {where}: {u.reason}")
        for n in self.notes:
            lines.append(f"  note: {n}")
        for o in self.outputs:
            lines.append(f"  wrote {o}")
        return "\n".join(lines)
