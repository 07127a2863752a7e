"""The package's constants the report quotes, read from its source (not imported: the report
needs no PETSc)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def lagged_threshold() -> int | None:
    """``LAGGED_LU_MIN_DOFS`` of ``clce_fem/fem/linsolve.py``."""
    source = (ROOT / "clce_fem" / "fem" / "linsolve.py").read_text()
    m = re.search(r"^LAGGED_LU_MIN_DOFS: int = ([\d_]+)", source, re.M)
    return int(m.group(1).replace("_", "")) if m else None


def default_line_search() -> str | None:
    """``DEFAULT_LINE_SEARCH`` of ``clce_fem/model/presets.py``."""
    source = (ROOT / "clce_fem" / "model" / "presets.py").read_text()
    m = re.search(r'^DEFAULT_LINE_SEARCH: str = "(\w+)"', source, re.M)
    return m.group(1) if m else None
