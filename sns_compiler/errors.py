"""Diagnostics: every problem in an input file is reported as ``file:line:col: what; expected``.

One exception type, :class:`SNSError`, carries one or more :class:`Diagnostic`. The CLI prints
them and exits with code 2; nothing else in the package raises to the user.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass, field

_BIDI = set(range(0x202A, 0x202F)) | set(range(0x2066, 0x206A))


def escape_controls(text: str) -> str:
    """``text`` with control characters (ESC, CR, NUL, DEL, C1, bidi overrides) shown as escapes,
    so that no message can move the cursor, recolour or rewrite the terminal; newlines and tabs
    are kept (messages use them for layout)."""
    if text.isprintable():
        return text
    out = []
    for ch in text:
        o = ord(ch)
        if ch in "\n\t" or not (o < 0x20 or 0x7F <= o < 0xA0 or o in _BIDI):
            out.append(ch)
        elif o <= 0xFF:
            out.append(f"\\x{o:02x}")
        else:
            out.append(f"\\u{o:04x}")
    return "".join(out)


@dataclass(frozen=True)
class Loc:
    """A place in a source file (1-based line and column)."""

    file: str
    line: int = 0
    col: int = 0

    def __str__(self) -> str:
        if self.line <= 0:
            return self.file
        return f"{self.file}:{self.line}:{self.col}"


@dataclass(frozen=True)
class Diagnostic:
    """One problem: where, what was found, and what was expected."""

    loc: Loc | None
    message: str
    expected: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)

    def __str__(self) -> str:
        where = f"{self.loc}: " if self.loc is not None else ""
        text = f"{where}{self.message}"
        if self.expected:
            text += f"; expected {self.expected}"
        for note in self.notes:
            text += f"\n    {note}"
        return escape_controls(text)


class SNSError(Exception):
    """A user-facing error: one or more diagnostics, each with its file position."""

    def __init__(self, diagnostics: Diagnostic | Iterable[Diagnostic]):
        if isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: list[Diagnostic] = list(diagnostics)
        super().__init__("\n".join(str(d) for d in self.diagnostics))

    def __reduce__(self):
        """Pickled as its diagnostics (a worker process's error reaches the parent whole; the
        default, the message string, would be rebuilt as one diagnostic per character)."""
        return (type(self), (self.diagnostics,))

    @classmethod
    def at(cls, loc: Loc | None, message: str, expected: str = "", *notes: str) -> SNSError:
        """An error of one diagnostic: ``SNSError.at(Loc("net.yaml", 3, 5), "unknown key 'x'",
        "one of a, b")`` reads ``net.yaml:3:5: unknown key 'x'; expected one of a, b``.
        ``loc`` None gives a message without a position; each note is one more indented line."""
        return cls(Diagnostic(loc, message, expected, tuple(notes)))

    def with_note(self, note: str) -> SNSError:
        """The same error with a note appended to every diagnostic (e.g. an instantiation chain)."""
        return SNSError(Diagnostic(d.loc, d.message, d.expected, d.notes + (note,)) for d in self.diagnostics)


class PositionedError(ValueError):
    """A problem inside one string value; ``offset`` is the 0-based position of its cause."""

    def __init__(self, message: str, offset: int = 0) -> None:
        super().__init__(message)
        self.message = message
        self.offset = offset

    def __str__(self) -> str:
        return self.message

    def show(self, text: str) -> str:
        """The message followed by the text and a caret under the offending position."""
        return f"{self.message}\n  {text}\n  {' ' * max(self.offset, 0)}^"


class ErrorCollector:
    """Collects diagnostics so that a file reports all its errors at once."""

    def __init__(self) -> None:
        self.diagnostics: list[Diagnostic] = []

    def add(self, loc: Loc | None, message: str, expected: str = "", notes: tuple[str, ...] = ()) -> None:
        """Record one problem; ``notes`` are extra lines such as the instantiation chain."""
        self.diagnostics.append(Diagnostic(loc, message, expected, tuple(notes)))

    def extend(self, err: SNSError) -> None:
        """Record every diagnostic of ``err`` (to keep collecting after a helper raised)."""
        self.diagnostics.extend(err.diagnostics)

    def __bool__(self) -> bool:
        return bool(self.diagnostics)

    def raise_if_any(self) -> None:
        """Raise one SNSError with all the recorded diagnostics, in order; nothing if none."""
        if self.diagnostics:
            raise SNSError(self.diagnostics)


def did_you_mean(word: str, candidates: Iterable[str]) -> str:
    """A ' (did you mean 'x'?)' suffix, or '' when nothing is close."""
    close = difflib.get_close_matches(str(word), [str(c) for c in candidates], n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""
