"""Tables of results: CSV files written atomically (temporary file, then rename).

The columns every sweep table starts with are :data:`COLUMNS`; any further keys of the rows
follow as extras, in order of first appearance. Booleans are written ``1``/``0``, floats with 10
significant digits, missing values empty. A reader never sees a half-written file: every write
goes to ``<name>.tmp-<pid>`` in the same directory and is renamed over the target.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

#: The required leading columns of a sweep table (units: kPa, -, -, deg, -, nm, bool).
COLUMNS: tuple[str, ...] = ("pressure_kPa", "length_strain", "diameter_strain", "twist_deg",
                            "thickness_ratio", "wavelength_nm", "stable")


def columns_for(rows: Iterable[dict], columns: Sequence[str] = COLUMNS) -> list[str]:
    """``columns`` followed by every other key of ``rows`` in order of first appearance."""
    out = list(columns)
    seen = set(out)
    for row in rows:
        for key in row:
            if key not in seen:
                seen.add(key)
                out.append(key)
    return out


def _fmt(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float) or hasattr(value, "dtype"):
        v = float(value)
        return "nan" if math.isnan(v) else f"{v:.10g}"
    return str(value)


def atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.tmp-{os.getpid()}")
    with open(tmp, "w", newline="") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _render(rows: Iterable[dict], columns: Sequence[str], header: bool = True) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    if header:
        writer.writerow(columns)
    for row in rows:
        writer.writerow([_fmt(row.get(c)) for c in columns])
    return buf.getvalue()


def write_csv(path: str | os.PathLike, rows: list[dict],
              columns: Sequence[str] | None = None) -> list[str]:
    """Write ``rows`` to ``path`` atomically. ``columns``: the exact column list (default
    :data:`COLUMNS` plus the rows' extra keys). Returns the columns written."""
    cols = columns_for(rows) if columns is None else list(columns)
    atomic_write(Path(path), _render(rows, cols))
    return cols


def append_row(path: str | os.PathLike, row: dict,
               columns: Sequence[str] | None = None) -> None:
    """Append one ``row`` to the table at ``path`` (created with a header if missing); the
    file is rewritten atomically, so it is complete after every call. The columns are those
    already in the file (new keys of ``row`` are dropped) or, for a new file, ``columns``
    (default :data:`COLUMNS` plus the row's extra keys)."""
    path = Path(path)
    if path.exists():
        text = path.read_text()
        cols = next(csv.reader([text.splitlines()[0]])) if text else None
    else:
        text, cols = "", None
    if cols is None:
        cols = columns_for([row]) if columns is None else list(columns)
        text = _render([], cols)
    atomic_write(path, text + _render([row], cols, header=False))


def read_csv(path: str | os.PathLike) -> list[dict]:
    """Read a table written by :func:`write_csv` back as dicts of floats (empty -> None)."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for row in rows:
        conv = {}
        for k, v in row.items():
            try:
                conv[k] = float(v) if v != "" else None
            except ValueError:
                conv[k] = v
        out.append(conv)
    return out
