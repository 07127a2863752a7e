"""The package's constants the report quotes, read from its source (not imported: the report
needs no PETSc)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def lagged_threshold() -> int | None:
    """``LAGGED_LU_MIN_DOFS`` of ``clce_fem/linsolve.py``."""
    m = re.search(r"^LAGGED_LU_MIN_DOFS: int = ([\d_]+)", (ROOT / "clce_fem" / "linsolve.py")
                  .read_text(), re.M)
    return int(m.group(1).replace("_", "")) if m else None


def default_line_search() -> str | None:
    """``DEFAULT_LINE_SEARCH`` of ``clce_fem/presets.py``."""
    m = re.search(r'^DEFAULT_LINE_SEARCH: str = "(\w+)"', (ROOT / "clce_fem" / "presets.py")
                  .read_text(), re.M)
    return m.group(1) if m else None
