"""One syntax for selecting names on the command line and in the API (docs/cli.md, "Names").

Used by ``sns run --record``, ``sns plot --names``, ``sns design tune --joints`` and
:meth:`Recording.select`. A *pattern* is matched against whole names:

* ``*`` any run of characters (dots included), ``?`` one character;
* ``[3]`` member 3 of a group, ``[1:3]`` members 1 and 2 (half-open, as in network files;
  either bound may be left out: ``[2:]``, ``[:4]``), ``[*]`` any member;
* a group's name without an index stands for all its members (``layer`` = ``layer[*]``),
  as in network files;
* anything else is literal.

A flag's value may list several patterns separated by commas (``--record 'a.*,b[0:2]'``), and
the flag may be repeated; a pattern that matches nothing is an error at the flag.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Sequence

from .errors import Loc, SNSError, did_you_mean

SYNTAX = "a name pattern: '*' and '?' wildcards, 'g[3]' a member, 'g[1:3]' members 1-2 (docs/cli.md)"
"""The pattern syntax in one line, the ``expected`` part of the error for a pattern that matches
nothing."""


def split_patterns(values: Iterable[str] | None) -> list[str]:
    """The patterns of a repeatable flag whose values may be comma-separated.

    Args:
        values: the flag's values as given (None when the flag is absent).

    Returns:
        The patterns in order, stripped of surrounding spaces; empty items are dropped
        (``["a, b", "c,"]`` gives ``["a", "b", "c"]``).
    """
    out: list[str] = []
    for v in values or []:
        out.extend(p.strip() for p in v.split(",") if p.strip())
    return out


def _index_predicate(body: str, pattern: str, flag: str | None) -> tuple[str, Callable[[int], bool] | None]:
    """Regex and member test for the text between ``[`` and ``]``."""
    body = body.strip()
    if body == "*":
        return r"\[(\d+)\]", None
    if body.isdigit():
        return re.escape(f"[{int(body)}]"), None
    m = re.fullmatch(r"(\d*)\s*:\s*(\d*)", body)
    if m:
        lo = int(m.group(1)) if m.group(1) else 0
        hi = int(m.group(2)) if m.group(2) else None
        return r"\[(\d+)\]", (lambda i: lo <= i and (hi is None or i < hi))
    raise SNSError.at(
        Loc(flag) if flag else None,
        f"{flag + ' ' if flag else ''}{pattern!r}: '[{body}]' is not a member index or a slice",
        "[3], [1:3], [2:], [:4] or [*]",
    )


class NameMatcher:
    """One pattern (syntax in the module docstring) translated once into a regular expression;
    call it with a name to test whether the whole name matches.

    Args:
        pattern: the pattern; a ``[`` without a closing ``]`` is literal.
        flag: the flag it came from, named in the error for a bad index.

    Raises:
        SNSError: the text between ``[`` and ``]`` is not a member index, a slice or ``*``.
    """

    def __init__(self, pattern: str, flag: str | None = None):
        self.pattern = pattern
        parts: list[str] = []
        tests: list[Callable[[int], bool] | None] = []
        i = 0
        while i < len(pattern):
            c = pattern[i]
            if c == "*":
                parts.append(".*")
            elif c == "?":
                parts.append(".")
            elif c == "[":
                j = pattern.find("]", i)
                if j < 0:  # a '[' without a closing ']' is literal
                    parts.append(re.escape(pattern[i:]))
                    break
                rx, test = _index_predicate(pattern[i + 1 : j], pattern, flag)
                parts.append(rx)
                if rx.startswith(r"\[("):
                    tests.append(test)
                i = j
            else:
                parts.append(re.escape(c))
            i += 1
        body = "".join(parts)
        if not pattern.endswith("]") or "[" not in pattern:  # a group name stands for its members
            body += r"(?:\[\d+\])?"
        self._rx = re.compile(body + r"\Z", re.DOTALL)
        self._tests = tests

    def __call__(self, name: str) -> bool:
        m = self._rx.match(name)
        if m is None:
            return False
        for k, test in enumerate(self._tests):
            if test is not None and not test(int(m.group(k + 1))):
                return False
        return True


def select(
    names: Sequence[str],
    patterns: Iterable[str],
    flag: str = "--names",
    what: str = "name",
    label: str | None = None,
) -> list[int]:
    """Indices into ``names`` matched by any of ``patterns``: the first pattern's hits in the
    order of ``names``, then the next pattern's new hits, and so on (each index once).

    Args:
        names: the names to choose from (neurons, recorded traces, joints).
        patterns: the patterns, already split (:func:`split_patterns`).
        flag: the flag they came from, where errors are reported.
        what: what a name is, for the message (``"neuron"``, ``"joint"``).
        label: how the message names a pattern (default: ``flag``).

    Returns:
        The indices matched, each once.

    Raises:
        SNSError: at ``flag``, for a malformed pattern, or one that matches nothing; the
            latter reads "<label> '<pattern>' matches no <what>", with a suggestion and a
            sample of the names.
    """
    hit = [False] * len(names)
    order: list[int] = []
    for pat in patterns:
        match = NameMatcher(pat, flag)
        found = False
        for i, n in enumerate(names):
            if match(n):
                found = True
                if not hit[i]:
                    hit[i] = True
                    order.append(i)
        if not found:
            sample = ", ".join(list(names)[:8]) + (" ..." if len(names) > 8 else "")
            raise SNSError.at(
                Loc(flag),
                f"{label or flag} {pat!r} matches no {what}{did_you_mean(pat, list(names)[:5000])}",
                f"{SYNTAX}; {what}s are: {sample or '(none)'}",
            )
    return order
