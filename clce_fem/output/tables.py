"""Tables of results: CSV files written atomically (temporary file, then rename).

The columns every sweep table starts with are :data:`COLUMNS`; any further keys of the rows
follow as extras, in order of first appearance. Booleans are written ``1``/``0``, floats with 10
significant digits, missing values empty. A reader never sees a half-written file: every write
goes to ``<name>.tmp-<pid>`` in the same directory and is renamed over the target.

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> from clce_fem.output.tables import read_csv, write_csv
>>> with tempfile.TemporaryDirectory() as tmp:
...     _ = write_csv(Path(tmp) / "sweep.csv", [{"pressure_kPa": 10.0, "stable": True}])
...     rows = read_csv(Path(tmp) / "sweep.csv")
>>> rows[0]["pressure_kPa"], rows[0]["stable"], rows[0]["twist_deg"]
(10.0, 1.0, None)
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

#: The ``path`` of the rows that trace a path through states the fibre under pressure control
#: does not visit (the arc length's and the volume path's through a snap); a volume-controlled
#: run's own rows are "volume-control".
OFF_PATH: tuple[str, ...] = ("arc-length", "volume")


def columns_for(rows: Iterable[dict], columns: Sequence[str] = COLUMNS) -> list[str]:
    """The columns of a table of ``rows``.

    Parameters
    ----------
    rows : iterable of dict
        The rows.
    columns : sequence of str, default :data:`COLUMNS`
        The leading columns.

    Returns
    -------
    list of str
        ``columns`` followed by every other key of ``rows`` in order of first appearance.

    Examples
    --------
    >>> from clce_fem.output.tables import columns_for
    >>> columns_for([{"pressure_kPa": 0.0, "a": 1}, {"b": 2}], columns=("pressure_kPa",))
    ['pressure_kPa', 'a', 'b']
    """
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
    """Write ``text`` to ``path`` through a temporary file and a rename.

    A reader sees the old file or the new one, never half of it.

    Parameters
    ----------
    path : Path
        The target (its folder is created).
    text : str
        The whole content.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from clce_fem.output.tables import atomic_write
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     atomic_write(Path(tmp) / "sub" / "note.txt", "done")
    ...     print(sorted(p.name for p in (Path(tmp) / "sub").iterdir()))
    ['note.txt']
    """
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
    """Write ``rows`` to ``path`` atomically.

    Parameters
    ----------
    path : str or path
        The CSV file.
    rows : list of dict
        The rows (booleans written 1/0, floats with 10 significant digits, missing empty).
    columns : sequence of str, optional
        The exact column list; default :data:`COLUMNS` plus the rows' extra keys.

    Returns
    -------
    list of str
        The columns written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from clce_fem.output.tables import write_csv
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     cols = write_csv(Path(tmp) / "t.csv", [{"pressure_kPa": 10.0, "lam": 1.0012345678901}])
    ...     print(Path(tmp, "t.csv").read_text().splitlines()[1])
    10,,,,,,,1.001234568
    >>> cols[-1]
    'lam'
    """
    cols = columns_for(rows) if columns is None else list(columns)
    atomic_write(Path(path), _render(rows, cols))
    return cols


def append_row(path: str | os.PathLike, row: dict,
               columns: Sequence[str] | None = None) -> None:
    """Append one row to a table, rewriting the file atomically (complete after every call).

    Parameters
    ----------
    path : str or path
        The CSV file (created with a header if missing).
    row : dict
        The row; keys not among the file's columns are dropped.
    columns : sequence of str, optional
        Columns of a new file; default :data:`COLUMNS` plus the row's extra keys.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from clce_fem.output.tables import append_row, read_csv
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     for p in (10.0, 20.0):
    ...         append_row(Path(tmp) / "t.csv", {"pressure_kPa": p, "extra": 1})
    ...     print([r["pressure_kPa"] for r in read_csv(Path(tmp) / "t.csv")])
    [10.0, 20.0]
    """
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
    """Read a table written by :func:`write_csv` back.

    Parameters
    ----------
    path : str or path
        The CSV file.

    Returns
    -------
    list of dict
        One dict per row: floats, ``None`` for empty cells, strings where not a number.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from clce_fem.output.tables import read_csv, write_csv
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     rows = [{"pressure_kPa": 5, "stable": False, "kind": "max"}]
    ...     _ = write_csv(Path(tmp) / "t.csv", rows)
    ...     row = read_csv(Path(tmp) / "t.csv")[0]
    >>> row["pressure_kPa"], row["stable"], row["kind"], row["length_strain"]
    (5.0, 0.0, 'max', None)
    """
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
