"""``run.toml`` from a case: the options of ``clce-fem inflate`` that repeat it
(``clce-fem inflate --config run.toml``), for runs made from Python.

Every value of the case is written explicitly, so the file repeats the case whatever the
defaults; what no option can express (a tip load other than the paper's or none, another
initial wavelength) is written as a comment. Units: the options' (mm, kPa, deg/mm, rad).
"""

from __future__ import annotations

import math
from pathlib import Path

from clce_fem.model import presets
from clce_fem.model.params import Case
from clce_fem.output.tables import atomic_write


def toml_value(value) -> str:
    """A TOML literal of ``value`` (str, bool, int, float incl. inf/nan, or a list of them).

    Examples
    --------
    >>> toml_value(1.5), toml_value(True), toml_value("a"), toml_value([1, 2])
    ('1.5', 'true', '"a"', '[1, 2]')
    """
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    text = str(value).replace("\\", "\\\\").replace('"', '\\"')
    return f'"{text}"'


def case_options(case: Case) -> tuple[dict[str, object], list[str]]:
    """The ``clce-fem inflate`` options (dashed names) that make ``case``, and comments for
    what no option expresses.

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> options, notes = case_options(make_case("twisted9", hand="left"))
    >>> options["alignment"], options["twist-density"], options["mu"], notes
    ('twisted', 9.0, 400.0, [])
    """
    g, m, pr, lo = case.geometry, case.material, case.programme, case.loading
    options: dict[str, object] = {
        "alignment": pr.alignment, "hand": pr.hand, "twist-density": pr.twist_density,
        "model": m.model, "energy": m.energy, "relaxation": m.relaxation, "rin": g.rin,
        "rout": g.rout,
        "length": g.length, "mu": m.mu, "r": m.r, "alpha": m.alpha, "mu2": m.mu2,
        "ns": pr.ns, "pmax": lo.pmax, "dp": lo.dp, "no-tip-load": lo.tip_load == 0.0}
    for key, value in (("jm", m.jm), ("delta", pr.delta), ("theta0", pr.theta0)):
        if value is not None and not (isinstance(value, float) and math.isinf(value)):
            options[key] = value
    notes = []
    if lo.tip_load not in (0.0, presets.TIP_LOAD_MN):
        notes.append(f"tip load {lo.tip_load:g} mN: no option (make_case(tip_load=...))")
    if case.wavelength0 != presets.WAVELENGTH0_NM[pr.alignment]:
        notes.append(f"initial wavelength {case.wavelength0:g} nm: no option "
                     "(make_case(wavelength0=...))")
    if (g.clamp_length, g.cap_length) != (1.0, 0.5):
        notes.append(f"clamp {g.clamp_length:g} mm, cap {g.cap_length:g} mm: no option")
    return options, notes


def write_run_toml(path: str | Path, case: Case, kinematics: str,
                   mesh: str | None = None) -> Path:
    """Write ``run.toml`` of ``case`` with ``kinematics`` (and the finite elements' ``mesh``
    level) to ``path``; returns it.

    Examples
    --------
    >>> import tempfile
    >>> from clce_fem.model.params import make_case
    >>> path = write_run_toml(f"{tempfile.mkdtemp()}/run.toml", make_case("twisted"),
    ...                       "thickwall")
    >>> path.read_text().splitlines()[1]
    'kinematics = "thickwall"'
    """
    options, notes = case_options(case)
    lines = ["# clce-fem inflate --config run.toml repeats this case (written from Python)",
             *[f"# {note}" for note in notes], f"kinematics = {toml_value(kinematics)}"]
    if mesh is not None and not str(mesh).endswith(".msh"):
        lines.append(f"mesh = {toml_value(mesh)}")
    lines += [f"{key} = {toml_value(value)}" for key, value in options.items()]
    path = Path(path)
    atomic_write(path, "\n".join(lines) + "\n")
    return path
