"""What a run found about the stability of its states, read off its rows.

A run's ``status`` ("completed", "ballooned", ...) says only how the stepping ended;
:func:`stability_findings` counts the recorded states with an unstable mode (``stable`` false:
the 3D tangent's inertia, or an axisymmetric run's Fourier check) and lists the circumferential
wavenumbers ``m`` that went unstable (``negative_modes_m<m>`` > 0). They go into ``run.json``
and, through :func:`describe`, into the line that ends a run. The rows may be those in memory
(``True``/``False``, ``""`` where not checked) or those read back from a CSV (``1.0``/``0.0``,
``None``).

Examples
--------
>>> from clce_fem.output.findings import describe, stability_findings
>>> rows = [{"pressure_kPa": 0.0, "stable": True, "negative_modes_m1": 0},
...         {"pressure_kPa": 40.0, "stable": False, "negative_modes_m1": 2}]
>>> describe(stability_findings(rows))
'1 of 2 states unstable, first at 40 kPa, wavenumbers m = 1'
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable

from clce_fem.output.tables import OFF_PATH

_WAVENUMBER = re.compile(r"negative_modes_m(\d+)$")


def _count(value) -> int | None:
    """A count column's value as an int; None where it was not computed."""
    if value is None or value == "" or isinstance(value, bool):
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return None if math.isnan(v) else int(round(v))


def _unstable(row: dict) -> bool | None:
    """Whether a row's state has an unstable mode; None where stability was not checked."""
    stable = row.get("stable")
    if isinstance(stable, bool):
        return not stable
    flag = _count(stable)
    if flag is not None:
        return flag == 0
    neg = _count(row.get("negative_modes"))
    return None if neg is None else neg > 0


def stability_findings(rows: Iterable[dict]) -> dict:
    """The stability of a run's recorded states, for ``run.json``.

    Parameters
    ----------
    rows : iterable of dict
        The recorded rows (``stable``, ``path``, ``pressure_kPa``, optionally
        ``negative_modes`` and ``negative_modes_m<m>``).

    Returns
    -------
    dict
        ``checked_states`` (rows whose stability was computed), ``unstable_states`` (of those,
        with an unstable mode under pressure control), ``unstable_off_path`` (of those, rows of
        a path through a snap, ``arc-length`` or ``volume``, where unstable states are
        expected), ``first_unstable_kPa`` (the pressure of the first, or None) and
        ``unstable_wavenumbers`` (sorted ``m`` with ``negative_modes_m<m>`` > 0 in a row; empty
        for a 3D run, which has no Fourier columns).

    Examples
    --------
    >>> from clce_fem.output.findings import stability_findings
    >>> stability_findings([{"pressure_kPa": 0.0, "stable": 1.0, "negative_modes_m0": 0.0},
    ...                     {"pressure_kPa": 5.0, "stable": 0.0, "negative_modes_m0": 1.0,
    ...                      "negative_modes_m2": 1.0, "path": "arc-length"},
    ...                     {"pressure_kPa": 9.0, "stable": "", "negative_modes": ""}])
    {'checked_states': 2, 'unstable_states': 1, 'unstable_off_path': 1,
     'first_unstable_kPa': 5.0, 'unstable_wavenumbers': [0, 2]}
    """
    checked = unstable = off_path = 0
    first = None
    wavenumbers: set[int] = set()
    for row in rows:
        for key, value in row.items():
            match = _WAVENUMBER.match(key)
            if match and (_count(value) or 0) > 0:
                wavenumbers.add(int(match.group(1)))
        state = _unstable(row)
        if state is None:
            continue
        checked += 1
        if state:
            unstable += 1
            off_path += row.get("path") in OFF_PATH
            if first is None:
                first = float(row["pressure_kPa"])
    return {"checked_states": checked, "unstable_states": unstable,
            "unstable_off_path": off_path, "first_unstable_kPa": first,
            "unstable_wavenumbers": sorted(wavenumbers)}


def describe(findings: dict) -> str:
    """The findings of :func:`stability_findings` in a few words, for the line ending a run.

    Parameters
    ----------
    findings : dict
        What :func:`stability_findings` returns.

    Returns
    -------
    str

    Examples
    --------
    >>> from clce_fem.output.findings import describe
    >>> describe({"checked_states": 0, "unstable_states": 0})
    'stability not checked'
    >>> describe({"checked_states": 8, "unstable_states": 0, "unstable_wavenumbers": []})
    'all 8 states stable'
    >>> describe({"checked_states": 8, "unstable_states": 3, "unstable_off_path": 2,
    ...           "first_unstable_kPa": 42.5, "unstable_wavenumbers": [0, 1]})
    '3 of 8 states unstable (2 on a path through a snap), first at 42.5 kPa, wavenumbers m = 0, 1'
    """
    n, bad = findings["checked_states"], findings["unstable_states"]
    if n == 0:
        return "stability not checked"
    if bad == 0:
        return f"all {n} states stable"
    text = f"{bad} of {n} states unstable"
    if findings.get("unstable_off_path"):
        text += f" ({findings['unstable_off_path']} on a path through a snap)"
    if findings.get("first_unstable_kPa") is not None:
        text += f", first at {findings['first_unstable_kPa']:g} kPa"
    if findings.get("unstable_wavenumbers"):
        text += ", wavenumbers m = " + ", ".join(map(str, findings["unstable_wavenumbers"]))
    return text
