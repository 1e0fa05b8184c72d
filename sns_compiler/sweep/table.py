"""The results table of a sweep: one row per variant, written atomically as CSV or Parquet.

Columns: ``variant`` (index in the sweep), the swept parameters (canonical units), the measures,
``status`` (ok / failed), ``error`` (the message of a failed variant), ``wall_s`` (seconds of
this variant; a batch's time is shared evenly), ``sweep`` (a digest of the settings every row
shares: network files, measures, duration, stimuli...), ``key`` (exact parameter values); the
last two let --resume tell finished rows of this sweep from anything else.
Floats are written exactly (shortest repr) so that a resumed table equals an uninterrupted one.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

from .. import fileio
from ..errors import Loc, SNSError

FORMATS = (".csv", ".parquet")
TAIL = ("status", "error", "wall_s", "sweep", "key")
TEXT = ("status", "error", "sweep", "key")


def table_format(path: str | Path, flag: str = "--out") -> str:
    """'.csv' or '.parquet' from the suffix (SNSError otherwise, or when pyarrow is missing)."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise SNSError.at(
            Loc(flag),
            f"{flag} {str(path)!r}: unknown table format '{suffix or '(none)'}'",
            "a .csv or .parquet file",
        )
    if suffix == ".parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise SNSError.at(
                Loc(flag),
                f"{flag} {str(path)!r}: Parquet needs pyarrow, which is not installed",
                "pip install 'sns-compiler[sweep]', or a .csv output",
            ) from None
    return suffix


def columns(params: list[str], rows: list[dict[str, Any]]) -> list[str]:
    """Column order: variant, parameters, measures (first seen first), then the fixed tail."""
    cols = ["variant", *params]
    seen = set(cols) | set(TAIL)
    for r in rows:
        for k in r:
            if k not in seen:
                seen.add(k)
                cols.append(k)
    return [*cols, *TAIL]


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    return str(v)


def write_table(path: str | Path, params: list[str], rows: list[dict[str, Any]], flag: str = "--out") -> None:
    """Write all ``rows`` (sorted by variant) to ``path`` atomically (temporary + rename)."""
    rows = sorted(rows, key=lambda r: r["variant"])
    cols = columns(params, rows)
    if Path(path).suffix.lower() == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        data = {}
        for c in cols:
            vals = [r.get(c) for r in rows]
            if c in TEXT:
                data[c] = pa.array([("" if v is None else str(v)) for v in vals], pa.string())
            elif c == "variant":
                data[c] = pa.array(vals, pa.int64())
            else:
                data[c] = pa.array([math.nan if v is None else float(v) for v in vals], pa.float64())
        table = pa.table(data)
        fileio.atomic_write_with(path, lambda fh: pq.write_table(table, fh), flag)
        return
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    fileio.atomic_write_text(path, buf.getvalue(), flag)


def read_table(path: str | Path, flag: str = "--out") -> list[dict[str, Any]]:
    """Rows of a table written by :func:`write_table` (for --resume and plotting)."""
    p = Path(path)
    where = Loc(str(path))
    if p.suffix.lower() == ".parquet":
        import pyarrow.parquet as pq

        try:
            t = pq.read_table(p).to_pydict()
        except Exception as exc:  # noqa: BLE001 - any corrupt file is one message
            raise SNSError.at(
                where, f"cannot read the sweep table ({str(exc)[:120]})", "a .parquet written by 'sns sweep'"
            ) from None
        n = len(next(iter(t.values()))) if t else 0
        rows = [{k: t[k][i] for k in t} for i in range(n)]
    else:
        text = fileio.read_input_text(p, where, "sweep table")
        rd = csv.reader(io.StringIO(text))
        try:
            head = next(rd)
        except StopIteration:
            return []
        rows = []
        for line_no, rec in enumerate(rd, start=2):
            if len(rec) != len(head):
                raise SNSError.at(
                    Loc(str(path), line_no, 1),
                    f"row has {len(rec)} cells, the header {len(head)}",
                    "a table written by 'sns sweep'",
                )
            row: dict[str, Any] = {}
            for k, v in zip(head, rec, strict=True):
                if k in TEXT:
                    row[k] = v
                elif k == "variant":
                    row[k] = int(v)
                else:
                    row[k] = float(v) if v != "" else math.nan
            rows.append(row)
    for k in ("variant", "status", "key"):
        if rows and k not in rows[0]:
            raise SNSError.at(where, f"not a sweep table (no column '{k}')", "a table written by 'sns sweep'")
    return rows
