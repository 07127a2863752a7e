"""The plan of a ``clce-fem sweep``: its options, the checked cases, and what their folders hold.

:func:`plan` reads the command line of :mod:`clce_fem.cli.sweep` into the sweep's options and one
checked case per value: the common options' :class:`~clce_fem.model.params.Case` with the swept
field replaced (:func:`vary`, ``dataclasses.replace``: nothing else changes; the alignment, model
and energy select the paper's defaults again), its output folder ``OUTPUT/<option>=<value>/``
and its identity (the case record, the kinematics, the mesh level). Every case is checked
(options, parameter ranges, the kinematics' mesh levels and seed, the 3D mesh size) before the
first one runs: bad input prints one line and exits with code 2.

:func:`inspect` says what to do with a case's folder (skip a case done, resume an interrupted
finite-element case from its checkpoint, run it; a folder holding another case is an error) and
:func:`results` reads the key results back from it (units: kPa, deg, s).
"""

from __future__ import annotations

import argparse
import difflib
import json
from dataclasses import replace
from pathlib import Path

from clce_fem.cli import parsers
from clce_fem.cli.options import Parser, add_case_arguments, case_from_args
from clce_fem.cli.parsers import ALL_KINEMATICS
from clce_fem.model.kinds import REDUCED
from clce_fem.model.params import Case, ParameterError, check_effect, make_case
from clce_fem.output.tables import read_csv

#: Statuses of a case that is done: ``ballooned`` is a result of the model, not a failure.
DONE: tuple[str, ...] = ("completed", "ballooned")
#: Options of the case commands a sweep cannot vary (set per case, or not of the case).
NOT_SWEPT: frozenset[str] = frozenset({"output", "config", "resume", "kinematics", "quiet",
                                       "render", "help"})
_TRUE, _FALSE = ("true", "yes", "on", "1"), ("false", "no", "off", "0")

#: Case options that are one field of the :class:`Case`: the sweep varies them with
#: ``dataclasses.replace``; the others (alignment, model, energy) select the paper's defaults
#: and rebuild the case from the options.
CASE_FIELDS: dict[str, tuple[str, str]] = {
    "rin": ("geometry", "rin"), "rout": ("geometry", "rout"), "length": ("geometry", "length"),
    "mu": ("material", "mu"), "r": ("material", "r"), "alpha": ("material", "alpha"),
    "mu2": ("material", "mu2"), "jm": ("material", "jm"),
    "hand": ("programme", "hand"), "twist_density": ("programme", "twist_density"),
    "delta": ("programme", "delta"), "theta0": ("programme", "theta0"),
    "ns": ("programme", "ns"),
    "pmax": ("loading", "pmax"), "dp": ("loading", "dp"), "no_tip_load": ("loading", "tip_load"),
}


def vary(case: Case, dest: str, value: object) -> Case:
    """``case`` with its field for the option ``dest`` set to ``value`` (option units: mm,
    kPa, deg/mm), nothing else changed.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> vary(make_case("twisted"), "twist_density", 9.0).programme.twist_density
    9.0
    """
    part, name = CASE_FIELDS[dest]
    if part == "programme":  # a twisted fibre's parameter changes nothing on another one
        check_effect(case.programme.alignment, name, value)
    if dest == "no_tip_load":
        value = 0.0 if value else make_case(case.programme.alignment).loading.tip_load
    return replace(case, **{part: replace(getattr(case, part), **{name: value})})


def sweep_parser() -> Parser:
    """Options of ``clce-fem sweep`` itself (every other option goes to each case).

    Returns
    -------
    Parser
        Parse with ``parse_known_args``: the rest are the cases' options.

    Examples
    --------
    >>> args, rest = sweep_parser().parse_known_args(
    ...     ["--over", "rout", "--values", "0.9", "1.0", "--kinematics", "membrane",
    ...      "--pmax", "20"])
    >>> args.over, args.values, rest
    ('rout', ['0.9', '1.0'], ['--pmax', '20'])
    """
    p = Parser(prog="clce-fem sweep", allow_abbrev=False,
               description="Run several cases one after another over one case option and "
                           "tabulate them (OUTPUT/sweep.csv, OUTPUT/sweep.json). Any other "
                           "option is an option of 'clce-fem inflate' (axisymmetric, 3d) or "
                           "'clce-fem membrane' (membrane, thickwall), passed to every case.",
               epilog="mpiexec -n N clce-fem sweep --kinematics 3d ... runs each case on N MPI "
                      "ranks, one case after another (no other parallelism). Done cases are "
                      "skipped, interrupted finite-element cases resumed from their checkpoint;"
                      " exit code 0 if every case completed or ballooned, 3 otherwise, 2 for "
                      "bad input. Units: lengths mm, moduli and pressures kPa, twist deg, "
                      "twist density deg/mm.")
    p.add_argument("--over", required=True, metavar="OPTION",
                   help="the case option to vary, e.g. twist-density, rout, pmax, mesh")
    p.add_argument("--values", required=True, nargs="+", metavar="V",
                   help="its values, one case each (in the option's units; true/false for a "
                        "flag such as no-tip-load)")
    p.add_argument("--kinematics", choices=ALL_KINEMATICS,
                   help="required: membrane or thickwall, the reduced study per case "
                        "(seconds); axisymmetric (a minute) or 3d (minutes to hours), "
                        "'clce-fem inflate' per case")
    p.add_argument("--model-kind", dest="kinematics", choices=ALL_KINEMATICS,
                   help=argparse.SUPPRESS)  # the old name, for old scripts
    p.add_argument("--output", default=None,
                   help="sweep folder (default runs/sweep-OPTION); case k in OUTPUT/OPTION=V")
    p.add_argument("--retry", action="store_true",
                   help="also re-run finite-element cases that stopped (from their "
                        "checkpoint if any)")
    return p


def _label(value: object) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return repr(value) if isinstance(value, float) else str(value)


def _plain(value: object) -> object:
    """``value`` as it reads back from a JSON record (inf, None, lists)."""
    return json.loads(json.dumps(value, default=str))


def _difference(a: object, b: object, path: str = "") -> str | None:
    """The first key path where the records ``a`` and ``b`` differ, with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            found = _difference(a.get(key), b.get(key), f"{path}.{key}" if path else key)
            if found:
                return found
        return None
    return None if a == b else f"{path} = {a!r} there, {b!r} now"


def _read_json(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def plan(argv: list[str]) -> tuple[argparse.Namespace, list[dict]]:
    """The sweep options and the checked cases of ``argv``.

    Bad input prints one line and raises ``SystemExit(2)`` before any case runs.

    Parameters
    ----------
    argv : list of str
        The sweep's command line (without ``sweep``).

    Returns
    -------
    tuple
        The sweep's options and one dict per case: ``value``, ``label``, ``folder``,
        ``case`` (the :class:`~clce_fem.model.params.Case`), ``args`` (its options) and
        ``ident`` (what its record must match).

    Examples
    --------
    >>> import tempfile
    >>> _, cases = plan(["--over", "rout", "--values", "0.9", "1.0", "--kinematics",
    ...                  "membrane", "--output", tempfile.mkdtemp()])
    >>> [c["label"] for c in cases], cases[1]["case"].geometry.rout
    (['rout=0.9', 'rout=1'], 1.0)
    """
    sp = sweep_parser()
    sargs, rest = sp.parse_known_args(argv)
    kind = sargs.kinematics
    if kind is None:
        sp.error("the following arguments are required: --kinematics")
    fe = kind not in REDUCED
    parser_of = parsers.inflate_parser if fe else parsers.membrane_parser
    actions = {a.dest: a for a in parser_of()._actions
               if a.option_strings and a.dest not in NOT_SWEPT}
    name = sargs.over.lstrip("-")
    dest = name.replace("-", "_")
    if dest not in actions:
        names = sorted(a.option_strings[0].lstrip("-") for a in actions.values())
        close = [n for n in names if n.startswith(name)] or difflib.get_close_matches(name, names)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        sp.error(f"--over '{name}' is not a case option of --kinematics {kind}{hint} (choose "
                 f"{' | '.join(names)})")
    action = actions[dest]
    option, flag = action.option_strings[0], action.nargs == 0
    name = option.lstrip("-")
    owned = {option: "the swept option: its values go in --values only",
             "--resume": "not a sweep option: the sweep resumes interrupted cases itself"}
    for key in (token.split("=", 1)[0] for token in rest):
        if key in owned:
            sp.error(f"{key} is {owned[key]}")
    root = Path(sargs.output or f"runs/sweep-{name}")
    common = parser_of().parse_args([*rest, "--kinematics", kind])  # exits 2 if bad
    base = case_from_args(common)  # exits 2 with one line if a parameter is out of range
    cases, seen = [], {}
    for text in sargs.values:
        if flag and text.lower() not in _TRUE + _FALSE:
            sp.error(f"--values {text!r} for the flag {option}: allowed true | false")
        value = _parse_value(sp, action, text, flag)
        label = f"{name}={_label(value)}"
        if label in seen:
            sp.error(f"--values repeats {name} = {_label(value)} ({seen[label]!r} and {text!r})")
        seen[label] = text
        folder = root / label
        args = argparse.Namespace(**{**vars(common), dest: value, "output": str(folder)})
        try:  # one field replaced, or (alignment, model, energy) the paper's defaults again
            case = (vary(base, dest, value) if dest in CASE_FIELDS
                    else case_from_args(args) if dest in _case_dests() else base)
        except ParameterError as err:
            sp.error(f"{label}: {err}")
        ident = {"case": _plain(case.to_dict()), "kinematics": kind}
        if fe:
            from clce_fem.fem import mesh as geometry
            from clce_fem.solvers import runner

            try:
                ident["mesh_level"], _ = runner.check_options(kind, args.mesh, args.seed)
                if kind == "3d":  # estimated cells vs memory
                    geometry.check_mesh_size(case.geometry, ident["mesh_level"])
            except ParameterError as err:
                sp.error(f"{label}: {err}")
        elif args.n_quad < 2:
            sp.error(f"n_quad = {args.n_quad} is out of range: allowed integer >= 2")
        cases.append({"value": value, "label": label, "folder": folder, "ident": ident,
                      "case": case, "args": args})
    sargs.over, sargs.option, sargs.root = name, option, root
    return sargs, cases


def _parse_value(sp: argparse.ArgumentParser, action: argparse.Action, text: str,
                 flag: bool) -> object:
    """``text`` as a value of the option ``action`` (its type and choices)."""
    if flag:
        return text.lower() in _TRUE
    try:
        value = action.type(text) if action.type is not None else text
    except (TypeError, ValueError):
        sp.error(f"--values for {action.option_strings[0]}: invalid "
                 f"{getattr(action.type, '__name__', '')} value: {text!r}")
    if action.choices is not None and value not in action.choices:
        sp.error(f"--values {text!r} for {action.option_strings[0]}: allowed "
                 + " | ".join(map(str, action.choices)))
    return value


def _case_dests() -> set[str]:
    """The destinations of the case options (:func:`add_case_arguments`)."""
    p = argparse.ArgumentParser(add_help=False)
    add_case_arguments(p)
    return {a.dest for a in p._actions}


def inspect(case: dict, kind: str, retry: bool = False) -> dict:
    """What to do with a planned case's folder.

    Parameters
    ----------
    case : dict
        One case of :func:`plan`.
    kind : str
        The kinematics.
    retry : bool
        Run again a finite-element case that stopped.

    Returns
    -------
    dict
        ``{"action": "skip" | "resume" | "run", "status"}``, or ``{"error": ...}`` when the
        folder holds a run of another case.

    Examples
    --------
    >>> import tempfile
    >>> _, cases = plan(["--over", "rout", "--values", "0.9", "--kinematics", "membrane",
    ...                  "--output", tempfile.mkdtemp()])
    >>> inspect(cases[0], "membrane")  # nothing there yet
    {'action': 'run', 'status': None}
    """
    folder, fe = case["folder"], kind not in REDUCED
    record = _read_json(folder / ("run.json" if fe else "summary.json"))
    if record is None:
        return {"action": "run", "status": None}
    here = {"case": record.get("case")}
    if fe:  # runs from before the axisymmetric solver were 3D runs
        here.update(kinematics=record.get("kinematics", "3d"),
                    mesh_level=record.get("mesh_level"))
    else:
        here["kinematics"] = (record.get("summary") or {}).get("kinematics")
    diff = _difference(here, case["ident"])
    if diff:
        return {"error": f"{folder} holds a run of another case ({diff}): remove that folder "
                         f"or choose another --output"}
    status = str(record.get("status", "unfinished"))
    if status in DONE or (status.startswith("stopped") and not retry):
        return {"action": "skip", "status": status}
    if fe and (folder / "checkpoint" / "state.json").exists():
        return {"action": "resume", "status": status}
    return {"action": "run", "status": status}


def results(folder: Path, kind: str) -> dict:
    """The key results of a case folder (whatever is there, also for a failed case).

    Parameters
    ----------
    folder : Path
        The case's folder.
    kind : str
        The kinematics.

    Returns
    -------
    dict
        Of :data:`~clce_fem.cli.sweep.COLUMNS`, those the folder gives (strains, kPa, deg, s).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> results(Path(tempfile.mkdtemp()), "membrane")["status"] is None  # an empty folder
    True
    """
    out: dict = {}
    if kind not in REDUCED:
        record = _read_json(folder / "run.json") or {}
        try:
            rows = read_csv(folder / "results.csv")
        except (OSError, ValueError):
            rows = []
        if rows:
            out["max_contraction"] = max(0.0, -min(r["length_strain"] for r in rows))
            out["max_diameter_strain"] = max(r["diameter_strain"] for r in rows)
            out["final_pressure_kPa"] = rows[-1]["pressure_kPa"]
            out["final_twist_deg"] = rows[-1]["twist_deg"]
        out.update(snap_pressure_kPa=(record.get("jumps") or [{}])[0].get("pressure_kPa"),
                   ballooning_kPa=record.get("limit_pressure_kPa"),  # None unless ballooned
                   status=record.get("status"))
        timings = record.get("timings") or {}
        if "total_s" in timings:
            out["wall_time_s"] = timings["total_s"] + float(record.get("setup_s", 0.0))
        return out
    record = _read_json(folder / "summary.json") or {}
    s, final = record.get("summary") or {}, (record.get("summary") or {}).get("final") or {}
    jumps = s.get("jumps_up") or []
    out.update(max_contraction=s.get("max_contraction"),
               max_diameter_strain=s.get("max_diameter_strain"),
               final_pressure_kPa=final.get("pressure_kPa"),
               final_twist_deg=final.get("twist_deg"),
               snap_pressure_kPa=jumps[0]["p_critical_kPa"] if jumps else None,
               ballooning_kPa=s.get("ballooning_kPa"), wall_time_s=record.get("wall_time_s"),
               status=record.get("status"))
    return out
