"""Every file the package reads or writes goes through here.

Writing (:func:`atomic_write_bytes`, :func:`atomic_write_text`, :func:`atomic_savez`,
:func:`atomic_write_with`, :func:`save_figure`):

* The target must be a regular file or a new name in an existing directory. Directories,
  devices (``/dev/null``, ``/dev/full``), FIFOs, sockets, ``""``, a path under a non-directory
  (``a.npz/x``) and anything under ``/proc``, ``/sys`` or ``/dev`` are refused with one
  :class:`SNSError` (exit 2 at the command line).
* A symlink is followed: when it points to a regular file (or to a new name in an existing
  directory) that file is replaced and the link is kept; a link to anything else is refused.
* The data goes to a temporary file beside the target (``.<name>.sns-tmp-<pid>-<random>``), is
  flushed and fsync'ed, then renamed over the target (POSIX ``rename`` is atomic), so the old file
  stays whole until the new one is complete. A new file gets mode ``0o666 & ~umask`` (the temporary
  is opened with mode 0o666, which the kernel masks); a replaced file keeps its permission bits.
* A full disk, a quota or a file-size limit (ENOSPC, EDQUOT, EFBIG; Python ignores SIGXFSZ) is an
  SNSError and leaves the existing file as it was; the temporary is removed on any exception,
  KeyboardInterrupt included. SIGINT and SIGTERM arriving *during* a write are held until the
  rename is done and then delivered, so a finished result is never lost to an interrupt at its
  final save.
* After a SIGKILL the temporary cannot be removed by the dying process; the next write of the same
  target removes temporaries of it whose writer process no longer exists.
* Missing parent directories are an error unless the caller passes ``make_parents=True`` (only
  the design tools do, for their documented figures directory).

Reading (:func:`read_input_bytes`, :func:`read_input_text`, :func:`resolve_input`): inputs must be
regular files no larger than :func:`limit` ``("file_bytes")``; a FIFO or a device is refused without
blocking (the file is opened with O_NONBLOCK and checked with fstat before reading). Imports and data
files resolve inside the root network's directory tree and the installed library
(``networks/lib``) unless outside paths are allowed (``sns ... --allow-outside`` or
``SNS_ALLOW_OUTSIDE=1``).

Limits (docs/language.md, section "Limits") are read from environment variables so that every entry
point (command line, Python API, worker processes) sees the same values.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import secrets
import signal
import stat
import threading
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from pathlib import Path
from typing import Any, BinaryIO

from .errors import Loc, SNSError
from .resources import library_dir

TEMP_TAG = ".sns-tmp-"
"""Marks a temporary file of an atomic write: ``.<name>.sns-tmp-<pid>-<random>`` beside the target."""
LIBRARY_DIR = library_dir()
"""The shipped subnetwork library: the checkout's ``networks/lib``, or the copy installed with the
package (:func:`sns_compiler.resources.library_dir`)."""
_SPECIAL_ROOTS = ("/proc", "/sys", "/dev")

LIMITS: dict[str, tuple[str, int, str]] = {
    "file_bytes": ("SNS_MAX_FILE_BYTES", 64 * 2**20, "size of one input file (YAML, .npy, .csv, .snsc)"),
    "snsc_bytes": ("SNS_MAX_SNSC_BYTES", 8 * 2**30, "uncompressed size of a compiled .snsc"),
    "yaml_nodes": ("SNS_MAX_YAML_NODES", 500_000, "YAML values in one file, aliases expanded"),
    "neurons": ("SNS_MAX_NEURONS", 10_000_000, "neurons in one network"),
    "synapses": ("SNS_MAX_SYNAPSES", 100_000_000, "synapses in one network"),
    "instances": ("SNS_MAX_INSTANCES", 1_000_000, "template instances in one network"),
    "template_depth": ("SNS_MAX_TEMPLATE_DEPTH", 100, "nesting depth of template instances"),
    "import_depth": ("SNS_MAX_IMPORT_DEPTH", 100, "length of a chain of imports"),
    "record_bytes": ("SNS_MAX_RECORD_BYTES", 4 * 2**30, "memory of one open-loop recording"),
    "steps": ("SNS_MAX_STEPS", 10_000_000_000, "neural steps of one run"),
}
"""The input-size limits: name -> (environment variable, default, what it bounds). Sizes are in
bytes, the others are counts; :func:`limit` reads the current value."""


def limit(name: str) -> int:
    """The current value of one of the :data:`LIMITS`.

    Args:
        name: a key of :data:`LIMITS`, e.g. ``"file_bytes"``.

    Returns:
        The value of its environment variable when set (an integer; ``1e9`` is accepted), else the
        default (bytes for the ``*_bytes`` limits, a count for the others).

    Raises:
        SNSError: the variable is set to something that is not a positive number.
        KeyError: ``name`` is not a limit.
    """
    var, default, what = LIMITS[name]
    text = os.environ.get(var)
    if not text:
        return default
    try:
        value = int(float(text))
    except (ValueError, OverflowError):
        raise SNSError.at(
            Loc(var), f"{var}={text!r} is not a number", f"a positive integer ({what})"
        ) from None
    if value <= 0:
        raise SNSError.at(Loc(var), f"{var}={text!r} is not positive", f"a positive integer ({what})")
    return value


def limit_error(loc: Loc | None, name: str, found: str) -> SNSError:
    """The error for an exceeded limit, naming the environment variable that raises it.

    Args:
        loc: where the input that exceeds it is (a file position, or None).
        name: a key of :data:`LIMITS`.
        found: what was found, e.g. ``"file of 80,000,000 bytes"``.

    Returns:
        The SNSError to raise (not raised here).
    """
    var, _, what = LIMITS[name]
    return SNSError.at(
        loc,
        f"{found} exceeds the limit of {limit(name):,} ({what})",
        f"a smaller input, or raise the limit with the environment variable {var}",
    )


def human_bytes(n: float) -> str:
    """A size in bytes as people read it: ``"512 B"``, ``"1.5 KiB"``, ``"4.0 GiB"`` (powers of
    1024, one decimal above bytes, up to EiB)."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if abs(n) < 1024 or unit == "EiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} EiB"  # pragma: no cover


# ------------------------------------------------------------------------------------ policy
_ALLOW_OUTSIDE: ContextVar[bool | None] = ContextVar("sns_allow_outside", default=None)


def outside_allowed() -> bool:
    """Whether inputs may come from outside the network's tree and the library.

    The ``sns`` network commands confine inputs (see :func:`confined`); the Python API, whose
    callers are programs (the test harness materialises libraries in temporary directories), does
    not unless it asks to. ``SNS_ALLOW_OUTSIDE=1`` allows everything everywhere.
    """
    if os.environ.get("SNS_ALLOW_OUTSIDE", "") not in ("", "0"):
        return True
    value = _ALLOW_OUTSIDE.get()
    return True if value is None else value


@contextlib.contextmanager
def confined(allow_outside: bool = False) -> Iterator[None]:
    """Within the block, imports and data files must lie under the root file's directory or the
    library (unless ``allow_outside``)."""
    token = _ALLOW_OUTSIDE.set(bool(allow_outside))
    try:
        yield
    finally:
        _ALLOW_OUTSIDE.reset(token)


def _path_problem(text: str) -> str | None:
    if text == "":
        return "the path is empty"
    if "\x00" in text:
        return "the path contains a NUL character"
    if len(text.encode("utf-8", "surrogateescape")) > 4095:
        return f"the path is {len(text)} characters long"
    if any(len(part.encode("utf-8", "surrogateescape")) > 255 for part in text.split("/")):
        return "a path component is longer than 255 bytes"
    return None


def resolve_input(
    base_dir: Path, rel: str, loc: Loc | None, roots: list[Path], what: str, expected: str
) -> Path:
    """Resolve an input (an import or a data file) named in a file.

    Args:
        base_dir: the directory of the file that names the input.
        rel: the path as written there (relative to ``base_dir``, or absolute).
        loc: where it is written, for the error messages.
        roots: the directories inputs must lie under (the root network's directory, the
            library), unless :func:`outside_allowed`.
        what: what the input is, for the messages (e.g. ``"import"``).
        expected: the ``expected`` text of the messages.

    Returns:
        The resolved path (symlinks followed).

    Raises:
        SNSError: at ``loc``, if the path is unusable (empty, too long, a NUL), missing, a
            symlink loop, outside ``roots`` while that is not allowed, or not a regular file.
    """
    problem = _path_problem(str(rel))
    if problem:
        raise SNSError.at(loc, f"{what} path: {problem}", expected)
    p = base_dir / str(rel)
    try:
        resolved = p.resolve(strict=True)
    except FileNotFoundError:
        raise SNSError.at(loc, f"{what} '{rel}' not found (looked for {p})", expected) from None
    except NotADirectoryError:
        raise SNSError.at(loc, f"{what} '{rel}': a parent is not a directory", expected) from None
    except RuntimeError:  # Python 3.11: symlink loop
        raise SNSError.at(loc, f"{what} '{rel}' is a symlink loop", expected) from None
    except OSError as exc:
        reason = "is a symlink loop" if exc.errno == errno.ELOOP else f"cannot be read ({exc.strerror})"
        raise SNSError.at(loc, f"{what} '{rel}' {reason}", expected) from None
    if not outside_allowed() and not any(_is_within(resolved, r) for r in roots):
        inside = " or ".join(str(r) for r in roots)
        raise SNSError.at(
            loc,
            f"{what} '{rel}' is outside the network's directory tree and the library ({resolved})",
            f"a file under {inside} (or pass --allow-outside)",
        )
    try:
        st = os.stat(resolved)
    except OSError as exc:
        raise SNSError.at(loc, f"{what} '{rel}' cannot be read ({exc.strerror})", expected) from None
    if not stat.S_ISREG(st.st_mode):
        raise SNSError.at(loc, f"{what} '{rel}' is {_kind(st.st_mode)}, not a regular file", expected)
    return resolved


def _is_within(p: Path, root: Path) -> bool:
    try:
        p.relative_to(root)
        return True
    except ValueError:
        return False


def read_input_bytes(path: str | Path, loc: Loc | None = None, what: str = "file") -> bytes:
    """The bytes of a regular file no larger than the ``file_bytes`` limit.

    Opens with O_NONBLOCK so that a FIFO never blocks, checks the type and size with fstat on the
    open descriptor (no race with a swap of the name), and reads at most limit + 1 bytes.

    Args:
        path: the file.
        loc: where to report a problem (default: the file itself).
        what: what the file is, for the messages.

    Returns:
        The file's content.

    Raises:
        SNSError: the file is missing, unreadable, a directory, FIFO, device or socket, or
            larger than the limit.
    """
    text = str(path)
    where = loc or Loc(text)
    problem = _path_problem(text)
    if problem:
        raise SNSError.at(where, f"cannot read {what}: {problem}", "a readable file")
    cap = limit("file_bytes")
    try:
        fd = os.open(text, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise SNSError.at(where, f"{what} not found", "an existing file") from None
    except IsADirectoryError:
        raise SNSError.at(where, f"{what} is a directory", "a regular file") from None
    except OSError as exc:
        reason = "is a symlink loop" if exc.errno == errno.ELOOP else f"cannot be read ({exc.strerror})"
        raise SNSError.at(where, f"{what} {reason}", "a readable regular file") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise SNSError.at(where, f"{what} is {_kind(st.st_mode)}, not a regular file", "a regular file")
        if st.st_size > cap:
            raise limit_error(where, "file_bytes", f"{what} of {st.st_size:,} bytes")
        chunks = []
        total = 0
        while True:
            try:
                b = os.read(fd, min(1 << 20, cap + 1 - total))
            except BlockingIOError:  # pragma: no cover - regular files do not block
                continue
            if not b:
                break
            chunks.append(b)
            total += len(b)
            if total > cap:
                raise limit_error(where, "file_bytes", f"{what} of more than {cap:,} bytes")
        return b"".join(chunks)
    except OSError as exc:
        raise SNSError.at(where, f"{what} cannot be read ({exc.strerror})", "a readable file") from None
    finally:
        os.close(fd)


def read_input_text(
    path: str | Path, loc: Loc | None = None, what: str = "file", display: str | None = None
) -> str:
    """:func:`read_input_bytes` decoded as UTF-8.

    Args:
        path: the file.
        loc: where to report a problem in reading it (default: the file itself).
        what: what the file is, for the messages.
        display: the name to show for a decoding error (default: ``path``).

    Returns:
        The text.

    Raises:
        SNSError: as :func:`read_input_bytes`, or the content is not UTF-8 (the message gives the
            line and column of the first bad byte).
    """
    data = read_input_bytes(path, loc, what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise SNSError.at(
            Loc(display or str(path), 1, 1),
            f"not UTF-8 text ({exc.reason} at line {line}, column {col})",
            f"a UTF-8 {what}",
        ) from None


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISLNK(mode):
        return "a symlink"
    return "a special file"


# ------------------------------------------------------------------------------------ writing
def check_output(path: str | Path, flag: str = "output", make_parents: bool = False) -> Path:
    """Check that ``path`` can be written as a regular file before any work is done.

    Nothing is created except, with ``make_parents``, missing parent directories.

    Args:
        path: the output file.
        flag: the command-line flag that named it (messages start with it), or a description
            such as ``"output"`` (then messages are at the path).
        make_parents: create missing parent directories instead of refusing them.

    Returns:
        The path to write: ``path`` resolved, the target of a symlink.

    Raises:
        SNSError: an empty or too long path, a path ending in ``/``, a symlink loop, a system
            path (``/proc``, ``/sys``, ``/dev`` except ``/dev/shm``), an existing target that is
            not a regular file, or a parent that is missing (without ``make_parents``) or not a
            directory.
    """
    text = os.fspath(path)
    where = Loc(flag) if flag.startswith("-") else Loc(text)
    label = f"{flag} {text!r}" if flag.startswith("-") else f"cannot write {text!r}"
    problem = _path_problem(text)
    if problem:
        raise SNSError.at(where, f"{label}: {problem}", "a file path")
    p = Path(text)
    try:
        target = p.resolve(strict=False)
    except (RuntimeError, OSError):
        raise SNSError.at(where, f"{label}: a symlink loop", "a file path") from None
    if text.endswith("/"):
        raise SNSError.at(where, f"{label}: ends with '/' (names a directory)", "a file path")
    if any(_is_within(target, Path(r)) for r in _SPECIAL_ROOTS) and not _is_within(target, Path("/dev/shm")):
        raise SNSError.at(where, f"{label}: {target} is a system path", "a file in a normal directory")
    try:
        st = os.stat(target)
    except FileNotFoundError:
        st = None
    except NotADirectoryError:
        raise SNSError.at(
            where, f"{label}: a parent is not a directory", "a path in an existing directory"
        ) from None
    except OSError as exc:
        raise SNSError.at(where, f"{label}: {exc.strerror}", "a writable file path") from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise SNSError.at(
            where, f"{label}: {target} is {_kind(st.st_mode)}", "a regular file or a new file name"
        )
    parent = target.parent
    try:
        pst = os.stat(parent)
    except FileNotFoundError:
        if not make_parents:
            raise SNSError.at(
                where, f"{label}: directory {parent} does not exist", "a path in an existing directory"
            ) from None
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise SNSError.at(
                where, f"{label}: cannot create {parent} ({exc.strerror})", "a writable directory"
            ) from None
        return target
    except NotADirectoryError:
        raise SNSError.at(
            where, f"{label}: a parent is not a directory", "a path in an existing directory"
        ) from None
    except OSError as exc:
        raise SNSError.at(where, f"{label}: {exc.strerror}", "a writable file path") from None
    if not stat.S_ISDIR(pst.st_mode):
        raise SNSError.at(where, f"{label}: {parent} is not a directory", "a path in an existing directory")
    return target


def output_directory(path: str | Path, flag: str = "--out") -> Path:
    """An output directory, created (with its parents) if missing, for the commands that
    document that they write one.

    Args:
        path: the directory.
        flag: the command-line flag that named it.

    Returns:
        The resolved directory.

    Raises:
        SNSError: an unusable path, a system path, a file in its place, or a directory that
            cannot be created.
    """
    text = os.fspath(path)
    problem = _path_problem(text)
    if problem:
        raise SNSError.at(Loc(flag), f"{flag} {text!r}: {problem}", "a directory path")
    target = Path(text).resolve()
    if any(_is_within(target, Path(r)) for r in _SPECIAL_ROOTS) and not _is_within(target, Path("/dev/shm")):
        raise SNSError.at(Loc(flag), f"{flag} {text!r}: {target} is a system path", "a normal directory")
    try:
        target.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise SNSError.at(
            Loc(flag), f"{flag} {text!r} exists and is not a directory", "a directory"
        ) from None
    except OSError as exc:
        raise SNSError.at(
            Loc(flag), f"{flag} {text!r}: cannot create it ({exc.strerror})", "a directory"
        ) from None
    return target


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return True
    return True


def clean_stale_temps(target: Path) -> int:
    """Remove the temporaries of ``target`` left by writers that no longer run (e.g. after a
    SIGKILL); those of live processes are left alone.

    Returns:
        The number of files removed.
    """
    prefix = f".{target.name}{TEMP_TAG}"
    removed = 0
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return 0
    for e in entries:
        if not e.name.startswith(prefix):
            continue
        pid_text = e.name[len(prefix) :].split("-", 1)[0]
        if not pid_text.isdigit():
            continue
        pid = int(pid_text)
        if pid == os.getpid() or _pid_alive(pid):
            continue
        with contextlib.suppress(OSError):
            os.unlink(e.path)
            removed += 1
    return removed


class _HeldSignals:
    """Hold SIGINT and SIGTERM while a write is in progress (main thread only); re-deliver after."""

    def __init__(self) -> None:
        self.pending: list[int] = []
        self.saved: dict[int, Any] = {}

    def __enter__(self) -> _HeldSignals:
        if threading.current_thread() is not threading.main_thread():
            return self
        for sig in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(sig) is None:  # a handler installed from C: leave it alone
                continue
            try:
                self.saved[sig] = signal.signal(sig, self._hold)
            except (ValueError, OSError):  # pragma: no cover
                pass
        return self

    def _hold(self, signum: int, frame: Any) -> None:
        self.pending.append(signum)

    def __exit__(self, *exc: Any) -> None:
        for sig, handler in self.saved.items():
            with contextlib.suppress(ValueError, OSError):
                signal.signal(sig, handler)
        if self.pending and exc[0] is None:
            for sig in dict.fromkeys(self.pending):
                handler = self.saved.get(sig)
                if callable(handler):
                    handler(sig, None)
                elif handler == signal.SIG_DFL:
                    if sig == signal.SIGINT:
                        raise KeyboardInterrupt
                    os.kill(os.getpid(), sig)


_WRITE_ERRORS = {
    errno.ENOSPC: "the disk is full",
    errno.EFBIG: "the file-size limit was reached",
    errno.EDQUOT: "the disk quota is exceeded",
}


def atomic_write_with(
    path: str | Path,
    writer: Callable[[BinaryIO], None],
    flag: str = "output",
    make_parents: bool = False,
) -> Path:
    """Write a file atomically: ``writer(fh)`` fills a temporary beside ``path``, which is
    fsync'ed and renamed over ``path`` (the module docstring has the guarantees).

    Args:
        path: the output file; checked first with :func:`check_output`.
        writer: called once with the temporary opened in binary mode.
        flag: the command-line flag (or description) that named the file, for the messages.
        make_parents: create missing parent directories.

    Returns:
        The path written (the target of a symlink).

    Raises:
        SNSError: as :func:`check_output`, or a full disk, quota or file-size limit (the existing
            file is left unchanged). An exception raised by ``writer`` propagates, and the
            temporary is removed.
    """
    target = check_output(path, flag, make_parents)
    where = Loc(flag) if flag.startswith("-") else Loc(os.fspath(path))
    label = f"{flag} {os.fspath(path)!r}" if flag.startswith("-") else f"cannot write {os.fspath(path)!r}"
    clean_stale_temps(target)
    try:
        old_mode = stat.S_IMODE(os.stat(target).st_mode)
    except OSError:
        old_mode = None
    tmp = None
    with _HeldSignals():
        try:
            fd = None
            for _ in range(20):
                tmp = target.parent / f".{target.name}{TEMP_TAG}{os.getpid()}-{secrets.token_hex(4)}"
                try:
                    fd = os.open(
                        tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666
                    )
                    break
                except FileExistsError:
                    continue
            if fd is None:  # pragma: no cover
                raise OSError(errno.EEXIST, "no free temporary name")
            with os.fdopen(fd, "wb") as fh:
                if old_mode is not None:
                    os.fchmod(fh.fileno(), old_mode)
                writer(fh)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, target)
            tmp = None
        except OSError as exc:
            reason = _WRITE_ERRORS.get(exc.errno or 0, exc.strerror or str(exc))
            raise SNSError.at(
                where,
                f"{label}: {reason}; the existing file is left unchanged",
                "a writable file with free space",
            ) from None
        finally:
            if tmp is not None:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
    return target


def atomic_write_bytes(
    path: str | Path, data: bytes, flag: str = "output", make_parents: bool = False
) -> Path:
    """Write ``data`` to ``path`` atomically (:func:`atomic_write_with`).

    Returns:
        The path written.

    Raises:
        SNSError: as :func:`atomic_write_with`.
    """
    return atomic_write_with(path, lambda fh: fh.write(data), flag, make_parents)


def atomic_write_text(path: str | Path, text: str, flag: str = "output", make_parents: bool = False) -> Path:
    """Write ``text`` to ``path`` as UTF-8, atomically (:func:`atomic_write_with`); newlines are
    written as given.

    Returns:
        The path written.

    Raises:
        SNSError: as :func:`atomic_write_with`.
    """
    return atomic_write_bytes(path, text.encode("utf-8"), flag, make_parents)


def atomic_savez(
    path: str | Path, arrays: dict[str, Any], flag: str = "output", make_parents: bool = False
) -> Path:
    """Write ``arrays`` as an uncompressed numpy archive (``np.savez``) atomically
    (:func:`atomic_write_with`); read it back with :func:`load_npz`.

    Args:
        path: the output file (conventionally ``.npz``).
        arrays: member name -> array; arrays of objects are not meant to be written (they could
            not be read back without pickle).
        flag: the flag (or description) that named the file, for the messages.
        make_parents: create missing parent directories.

    Returns:
        The path written.
    """
    import numpy as np

    return atomic_write_with(path, lambda fh: np.savez(fh, **arrays), flag, make_parents)


FIGURE_FORMATS = ("png", "svg", "pdf")
"""The figure formats the commands write, chosen by the output file's extension."""


def figure_format(path: str | Path, flag: str = "--out", formats: tuple[str, ...] = FIGURE_FORMATS) -> str:
    """The image format of a figure path, from its extension (case ignored).

    Args:
        path: the output file.
        flag: the flag (or description) that named it, for the message.
        formats: the formats accepted.

    Returns:
        The format, e.g. ``"png"``.

    Raises:
        SNSError: the extension is not one of ``formats`` (checked before the figure is made).
    """
    fmt = Path(os.fspath(path)).suffix.lower().lstrip(".")
    if fmt not in formats:
        raise SNSError.at(
            Loc(flag) if flag.startswith("-") else Loc(os.fspath(path)),
            f"{flag} {os.fspath(path)!r}: unknown image format '.{fmt}'",
            ", ".join("." + f for f in formats),
        )
    return fmt


def save_figure(
    fig: Any, path: str | Path, flag: str = "output", make_parents: bool = False, **kw: Any
) -> Path:
    """Save a matplotlib figure atomically, in the format its extension names.

    Args:
        fig: a ``matplotlib.figure.Figure``.
        path: the output file (.png, .svg or .pdf).
        flag: the flag (or description) that named it, for the messages.
        make_parents: create missing parent directories.
        **kw: passed on to ``fig.savefig`` (e.g. ``dpi``).

    Returns:
        The path written.

    Raises:
        SNSError: as :func:`figure_format` and :func:`atomic_write_with`.
    """
    fmt = figure_format(path, flag)
    return atomic_write_with(path, lambda fh: fig.savefig(fh, format=fmt, **kw), flag, make_parents)


def sigterm_as_interrupt() -> None:
    """Make SIGTERM raise KeyboardInterrupt (main thread), so that a run stopped by SIGTERM keeps its
    partial recording like one stopped by Ctrl-C."""
    if threading.current_thread() is not threading.main_thread():
        return

    def handler(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    with contextlib.suppress(ValueError, OSError):
        signal.signal(signal.SIGTERM, handler)


__all__ = [
    "FIGURE_FORMATS",
    "LIBRARY_DIR",
    "LIMITS",
    "TEMP_TAG",
    "atomic_savez",
    "atomic_write_bytes",
    "atomic_write_text",
    "atomic_write_with",
    "check_output",
    "clean_stale_temps",
    "confined",
    "figure_format",
    "human_bytes",
    "limit",
    "limit_error",
    "load_npz",
    "npy_from_bytes",
    "outside_allowed",
    "output_directory",
    "read_input_bytes",
    "read_input_text",
    "resolve_input",
    "save_figure",
    "sigterm_as_interrupt",
]


def npy_from_bytes(data: bytes) -> Any:
    """An array from the bytes of a ``.npy`` file, its header checked against its size before
    anything is allocated (a forged header cannot ask for terabytes).

    Raises:
        ValueError: an unknown ``.npy`` version, an object or structured dtype, or a shape that
            does not match the stored bytes.
    """
    import numpy as np

    buf = io.BytesIO(data)
    version = np.lib.format.read_magic(buf)
    if version == (1, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(buf)
    elif version in ((2, 0), (3, 0)):
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(buf)
    else:
        raise ValueError(f"npy format {version}")
    if dtype.hasobject or dtype.fields is not None:
        raise ValueError(f"dtype {dtype} is not a plain array")
    count = 1
    for n in shape:
        count *= int(n)
    if count * dtype.itemsize != len(data) - buf.tell():
        raise ValueError(f"shape {shape} does not match the {len(data) - buf.tell()} stored bytes")
    arr = np.frombuffer(data, dtype=dtype, count=count, offset=buf.tell())
    return arr.reshape(shape, order="F" if fortran else "C").copy()


def load_npz(path: str | Path, what: str, expected: str, cap_name: str = "snsc_bytes") -> dict[str, Any]:
    """The arrays of a numpy archive, checked before anything is allocated: a regular file, a valid
    zip whose members are ``.npy`` arrays of plain dtypes (no objects, no pickle) whose headers
    agree with their stored sizes, in total no larger than the ``cap_name`` limit.

    Args:
        path: the archive (.npz, .snsc).
        what: what the file should be, for the messages (e.g. ``"recording"``).
        expected: the ``expected`` text of the messages.
        cap_name: the key of :data:`LIMITS` that bounds the uncompressed size.

    Returns:
        Member name (without ``.npy``) -> array.

    Raises:
        SNSError: naming the file, if it is missing, not a regular file, empty, truncated,
            corrupted, forged or larger than the limit once uncompressed.
    """
    import zipfile

    import numpy as np

    name = os.fspath(path)
    where = Loc(name)
    problem = _path_problem(name)
    if problem:
        raise SNSError.at(where, f"cannot read {what}: {problem}", expected)
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise SNSError.at(where, "file not found", expected) from None
    except OSError as exc:
        raise SNSError.at(where, f"cannot read {what} ({exc.strerror})", expected) from None
    cap = limit(cap_name)
    out: dict[str, Any] = {}
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        raise SNSError.at(where, f"{what} is {_kind(st.st_mode)}, not a regular file", expected)
    with os.fdopen(fd, "rb") as fh:
        if st.st_size == 0:
            raise SNSError.at(where, f"{what} is empty", expected)
        try:
            zf = zipfile.ZipFile(fh)
        except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
            raise SNSError.at(where, f"not a {what} (not a numpy archive: {exc})", expected) from None
        with zf:
            total = 0
            infos = zf.infolist()
            if len(infos) > 256:
                raise SNSError.at(where, f"not a {what} ({len(infos)} members)", expected)
            for info in infos:
                total += info.file_size
                if total > cap:
                    raise limit_error(where, cap_name, f"{what} expanding to more than {total:,} bytes")
            for info in infos:
                key = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
                try:
                    with zf.open(info) as member:
                        version = np.lib.format.read_magic(member)
                        if version == (1, 0):
                            shape, fortran, dtype = np.lib.format.read_array_header_1_0(member)
                        elif version in ((2, 0), (3, 0)):
                            shape, fortran, dtype = np.lib.format.read_array_header_2_0(member)
                        else:
                            raise ValueError(f"npy format {version}")
                        if dtype.hasobject or dtype.kind not in "biufcUS" or dtype.fields is not None:
                            raise ValueError(f"array '{key}' has dtype {dtype}")
                        count = 1
                        for n in shape:
                            count *= int(n)
                        header = member.tell()
                        if count * dtype.itemsize != info.file_size - header:
                            raise ValueError(
                                f"array '{key}' of shape {shape} does not match its "
                                f"{info.file_size - header} stored bytes"
                            )
                        data = member.read(count * dtype.itemsize)
                        arr = np.frombuffer(data, dtype=dtype, count=count)
                        arr = arr.reshape(shape, order="F" if fortran else "C").copy()
                except SNSError:
                    raise
                except (ValueError, OSError, EOFError, zipfile.BadZipFile, NotImplementedError) as exc:
                    raise SNSError.at(where, f"not a valid {what} ({exc})", expected) from None
                except Exception as exc:  # noqa: BLE001 - zlib.error, struct.error, ...
                    raise SNSError.at(
                        where, f"not a valid {what} ({type(exc).__name__}: {exc})", expected
                    ) from None
                out[key] = arr
    return out
