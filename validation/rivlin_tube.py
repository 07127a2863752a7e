"""Item 1's tube (``v_rivlin.py``): the neo-Hookean closed tube as a case, its mesh levels and
pressures, Rivlin's exact solution (:func:`exact_tube`), the cached 3D tables (:func:`load`)
and their comparison with the exact solution: errors (:func:`compare`), the work of the
pressure against the stored energy (:func:`work_check`) and the convergence rates
(:func:`convergence`)."""

from __future__ import annotations

from dataclasses import replace

from clce_fem.fem.mesh import CURVED_SUFFIX, LEVELS, MeshSizes
from clce_fem.fem.numerics import PENALTY_BULK_RATIO
from clce_fem.reduced.rivlin import Tube
from validation import vlib
from validation.vlib import pointwise_case

#: The tube (mm, kPa): the longitudinal sample's cross-section and length.
ALIGNMENT = "longitudinal"
MU = 350.0
#: Pressures as fractions of the limit-point pressure: the levels' spacing and the last one.
DP_FRACTION = {"coarse": 0.05, "default": 0.1, "fine": 0.25, "finer": 0.5}
PMAX_FRACTION = {"coarse": 0.95, "default": 0.95, "fine": 0.95, "finer": 0.5}
#: The levels run by default, straight-sided; ``<level>-p2`` (curved, quadratic geometry:
#: :data:`clce_fem.fem.mesh.CURVED_SUFFIX`) takes its level's pressures.
LEVEL_NAMES = ("coarse", "default", "fine", "finer")
#: One level beyond fine: 1.5x the fine resolution through the wall and around.
FINER = MeshSizes(n_wall=6, n_circ=48, axial_size=0.35, end_axial_size=0.175)
#: The fractions of the limit pressure at which the convergence rate is fitted.
RATE_FRACTIONS = (0.5,)
QUANTITIES = (("b", "outer radius b"), ("lam", "axial stretch"), ("t", "wall thickness"))
TARGET_REL_ERR = 5e-3  # default mesh's target (item 1)
TARGET_J = vlib.TARGET_J


def base_level(level: str) -> str:
    """``coarse`` for ``coarse`` and ``coarse-p2``."""
    return level.removesuffix(CURVED_SUFFIX)


def series(level: str) -> str:
    """The geometry of a level: ``straight`` (affine tetrahedra) or ``curved`` (quadratic)."""
    return "curved" if level.endswith(CURVED_SUFFIX) else "straight"


def sizes_of(level: str) -> MeshSizes:
    """The mesh sizes of a level: its base level's (:data:`FINER` for ``finer``), quadratic
    geometry for a curved one."""
    base = FINER if base_level(level) == "finer" else LEVELS[base_level(level)]
    return replace(base, order=2) if series(level) == "curved" else base


def tube_case(pmax: float, dp: float):
    """The neo-Hookean closed tube as a :class:`clce_fem.model.params.Case` (ns = 2: with ``r = 1``
    the directors carry no energy)."""
    return pointwise_case(ALIGNMENT, r=1.0, alpha=0.0, mu=MU, ns=2, tip_load=False,
                          pmax=pmax, dp=dp)


def exact_tube() -> Tube:
    """Rivlin's exact solution for the tube (:class:`clce_fem.reduced.rivlin.Tube`)."""
    g = tube_case(1.0, 1.0).geometry
    return Tube(g.rin, g.rout, MU)


def compare(rows: list[dict], tube: Tube) -> list[dict]:
    """Per pressure: 3D and exact ``b, lam, t`` and their relative errors, the pressure
    residual and the J errors."""
    g = tube_case(1.0, 1.0).geometry
    _, p_lim = tube.limit_point()
    out = []
    for r in rows:
        P = r["pressure_kPa"]
        if P <= 0:
            continue
        ex = tube.state(P)
        b = g.rout * (1 + r["diameter_strain"])
        a = g.rin * (1 + r["inner_diameter_strain"])
        lam = r["lam_ff"]
        got = {"b": b, "lam": lam, "t": b - a}
        ref = {"b": ex["b"], "lam": ex["lam"], "t": ex["thickness"]}
        row = {"pressure_kPa": P, "p_fraction": P / p_lim}
        for k in got:
            row[f"{k}_3d"], row[f"{k}_exact"] = got[k], ref[k]
            row[f"err_{k}"] = vlib.rel_err(got[k], ref[k])
        row["err_length_strain"] = vlib.rel_err(lam - 1, ex["lam"] - 1)
        row["err_diameter_strain"] = vlib.rel_err(b / g.rout - 1, ex["diameter_strain"])
        row["pressure_residual"] = tube.pressure(a, lam) / P - 1
        row["J_err_max"] = r["max_J_error"]
        row["J_err_mid_max"] = r["J_err_mid_max"]
        row["J_err_mid_rms"] = r["J_err_mid_rms"]
        out.append(row)
    return out


def work_check(rows: list[dict]) -> dict[str, float]:
    """``int P dV`` (trapezoid and PCHIP) against the stored energy at the last level (uJ)."""
    P = [r["pressure_kPa"] for r in rows]
    V = [r["volume_mm3"] for r in rows]
    trap, cubic = vlib.work_integral(P, V)
    E = rows[-1]["stored_energy_uJ"]
    return {"work_trapezoid_uJ": trap, "work_pchip_uJ": cubic, "stored_energy_uJ": E,
            "mismatch_trapezoid": trap / E - 1, "mismatch_pchip": cubic / E - 1}


def exact_work_check(pressures: list[float], tube: Tube) -> dict[str, float]:
    """The same quadrature of ``int P dV`` applied to the exact solution at the same pressure
    samples (per unit length): the quadrature error to expect."""
    P = [0.0] + [p for p in pressures if p > 0]
    st = [tube.state(p) for p in P]
    trap, cubic = vlib.work_integral(P, [s["volume_per_length"] for s in st])
    E = st[-1]["energy_per_length"]
    return {"mismatch_trapezoid": trap / E - 1, "mismatch_pchip": cubic / E - 1}


def table_name(level: str, quick: bool = False, degree: int = 2, bulk: float = 0.0) -> str:
    """``rivlin_<level>`` with :func:`vlib.variant_name`'s suffixes."""
    return vlib.variant_name(f"rivlin_{level}", quick, degree, bulk)


def load(quick: bool = False, degree: int = 2, bulk: float = 0.0) -> dict[str, list[dict]]:
    """Cached 3D tables by level (those present) of the displacement ``degree`` and the
    penalty ``bulk``."""
    out = {}
    for level in (*LEVEL_NAMES, *(name + CURVED_SUFFIX for name in LEVEL_NAMES)):
        rows = vlib.read_table(table_name(level, quick, degree, bulk))
        if rows:
            out[level] = rows
    return out


def convergence(tables: dict[str, list[dict]], tube: Tube, geometry: str = "straight") -> dict:
    """``(quantity, P fraction) -> (rate, h list, error list)`` over the levels present of the
    series ``geometry`` (:func:`series`)."""
    rates: dict = {}
    tables = {k: v for k, v in tables.items() if series(k) == geometry}
    for frac in RATE_FRACTIONS:
        for key in (*[k for k, _ in QUANTITIES], "pressure_residual", "J_err_mid_max"):
            hs, es = [], []
            for rows in tables.values():
                for r, c in zip([r for r in rows if r["pressure_kPa"] > 0], compare(rows, tube),
                                strict=True):
                    if abs(c["p_fraction"] - frac) < 1e-6:
                        hs.append(r["h_mm"])
                        es.append(abs(c[f"err_{key}"] if key in dict(QUANTITIES) else c[key]))
            if len(hs) >= 2:
                rates[(key, frac)] = (vlib.fit_rate(hs, es), hs, es)
    return rates


#: Solver variants run beside the defaults: (label, degree, kappa/mu, command flags).
VARIANTS = (("P3-P2", 3, 0.0, "--degree 3"),
            (f"penalty kappa = {PENALTY_BULK_RATIO:g} mu", 2, PENALTY_BULK_RATIO,
             f"--bulk-ratio {PENALTY_BULK_RATIO:g}"))
