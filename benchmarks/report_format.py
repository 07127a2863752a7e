"""Text helpers shared by the report modules: the logged command of a section, a result's
load averages, and numbers that may be missing."""

from __future__ import annotations


def logged(log: list, needle: str, last: bool = False) -> str:
    """The first (``last``: the latest) logged command containing ``needle``."""
    for entry in (reversed(log) if last else log):
        if needle in entry["command"]:
            return entry["command"]
    return "(not run)"


def loads(r: dict) -> str:
    """The machine's load average at the start and end of the run of result ``r``."""
    m = r.get("machine", {})
    a, b = m.get("load_avg_1_5_15", ["?"])[0], m.get("load_avg_end", ["?"])[0]
    return f"load average (1 min) {a} at start, {b} at end, on {m.get('cores', '?')} cores"


def fmt(x: float | None, nd: int = 3) -> str:
    """``x`` with ``nd`` decimals, ``-`` if it is missing."""
    return "-" if x is None else f"{x:.{nd}f}"
