"""One answer past the snap: the four samples' axisymmetric programmes with the pointwise and the
relaxed (laminate) energy on four meridian levels.

Each of the paper's samples (polydomain, longitudinal, circumferential, twisted 18 deg/mm) is
inflated through its whole programme (paper's geometry, material, tip load and pressure range,
10 kPa levels, pressure steps cut to 1/64 of a level before a branch is taken to have ended;
snaps landed by the path in volume) with ``--kinematics axisymmetric`` on the
levels :data:`LEVELS`, with ``--relaxation none`` and ``laminate``. Per run: how it ends, its
jumps (pressures and landing states), the wall time, the Newton iterations, the Fourier
stability (which wavenumbers go unstable) and the ellipticity columns; per sample and energy, the
differences between successive levels: of the jump pressures, and of the curves on the
programme's pressure levels (length and diameter strain in % of the undeformed length and
diameter, twist in degrees). Convergence target with the relaxed energy: the two finest levels
within :data:`JUMP_TARGET_KPA` in the jump pressures and :data:`CURVE_TARGET` in the curves.

    python -m validation.v_relaxation [--quick] [--reuse] [--samples A,B] [--levels A,B]
                                      [--relaxations none,laminate]

Outputs ``data/v_relax_<sample>_<level>_<relaxation>.csv`` (every recorded state of a run) and
``..._summary.csv`` (its summary), ``data/v_relaxation.csv`` (all summaries) and
``figures/v_relaxation.png``; ``data/v_relaxation_second.csv`` (where laminates within
laminates lower the first-order relaxed energy further). Runtime: about an hour and a half
on two cores for everything (``--quick``: the twisted sample, coarse only); runs already in
``data/`` are kept unless ``--rerun``. The report's section is
:mod:`validation.v_relaxation_report`.
"""

from __future__ import annotations

import argparse
import math
import sys

from clce_fem import inflate, make_case
from validation import vlib

SAMPLES = ("polydomain", "longitudinal", "circumferential", "twisted18")
LEVELS = ("coarse", "default", "fine", "finer")
RELAXATIONS = ("none", "laminate")
JUMP_TARGET_KPA = 0.2
CURVE_TARGET = 0.01
COMMAND = "python -m validation.v_relaxation"
#: The smallest pressure step (of the 10 kPa levels) before a branch is taken to have ended:
#: finer than the default, so that a jump pressure is known to within 0.16 kPa.
MIN_STEP = 1 / 64
#: The recorded columns kept per state.
KEEP = ("pressure_kPa", "length_strain", "diameter_strain", "twist_deg", "wavelength_nm",
        "stable", "path", "newton_its", "negative_modes", "negative_modes_m0",
        "negative_modes_m1", "negative_modes_m2", "negative_modes_m3", "negative_modes_m4",
        "ellipticity_min", "nonelliptic_fraction", "ellipticity_min_relaxed",
        "laminate_fraction", "max_J_error", "max_J_error_middle")


def run_name(sample: str, level: str, relaxation: str) -> str:
    """The cached table of one run."""
    return f"relax_{sample}_{level}_{relaxation}"


def one_run(sample: str, level: str, relaxation: str) -> dict:
    """Inflate one sample on one level with one energy; cache its states; its summary row."""
    from clce_fem.solvers.control import StepControl

    case = make_case(sample, relaxation=relaxation)
    run = inflate(case, "axisymmetric", level, progress=None,
                  control=StepControl(min_step=MIN_STEP))
    vlib.write_table(run_name(sample, level, relaxation),
                     [{k: r.get(k, "") for k in KEEP} for r in run.rows])
    snaps = [j for j in run.jumps if j.get("snap", True)]
    unstable_m = sorted({k.removeprefix("negative_modes_m") for r in run.rows
                         for k, v in r.items() if k.startswith("negative_modes_m")
                         and isinstance(v, (int, float)) and v > 0 and r.get("path")
                         == "pressure"})
    row = {"sample": sample, "level": level, "relaxation": relaxation,
           "status": run.status[:60], "last_kPa": run.rows[-1]["pressure_kPa"],
           "jumps": len(snaps), "jump_kPa": " ".join(f"{j['pressure_kPa']:.2f}" for j in snaps),
           "methods": " ".join(j.get("method", "") for j in snaps),
           "unstable_m": " ".join(unstable_m),
           "newton_its": sum(int(r.get("newton_its") or 0) for r in run.rows),
           "states": len(run.rows), "wall_s": run.timings.get("total_s")}
    if snaps:
        to = snaps[0]["to"]
        row.update(first_jump_kPa=snaps[0]["pressure_kPa"],
                   land_length=to["length_strain"], land_diameter=to["diameter_strain"],
                   land_twist=to["twist_deg"])
    vlib.write_table(run_name(sample, level, relaxation) + "_summary", [row])
    print(row, flush=True)
    return row


def summaries() -> list[dict]:
    """The summary rows of every cached run, in the order samples, energies, levels."""
    rows = []
    for sample in SAMPLES:
        for relaxation in RELAXATIONS:
            for level in LEVELS:
                rows += vlib.read_table(run_name(sample, level, relaxation) + "_summary") or []
    return rows


def second_level_rows(n: int = 40, seed: int = 0) -> list[dict]:
    """Where first-order laminates are not enough: per sample, ``n`` homogeneous wall states
    over the range the inflated fibres visit (hoop stretch 1-2.4, axial 0.55-1.1, twist shear
    -0.3-0.3, in (e_r, e_theta, e_z)): how many lose ellipticity, how many of their
    first-order relaxations are still not rank-one convex (min q/mu < -1e-6) and how much
    energy laminates within laminates gain there (W1 - W2, over mu)."""
    import numpy as np

    from clce_fem.model.director import helix_angles
    from clce_fem.model.ellipticity import acoustic_minimum
    from clce_fem.model.laminate import level_energy
    from clce_fem.model.material import response

    rng = np.random.default_rng(seed)
    out = []
    for sample in SAMPLES:
        case = make_case(sample)
        mat, theta = case.material, helix_angles(case.programme, case.geometry.rout)
        n0 = np.stack([0 * theta, np.sin(theta), np.cos(theta)], axis=1)
        lt, lz = rng.uniform(1.0, 2.4, n), rng.uniform(0.55, 1.1, n)
        F = np.zeros((n, 3, 3))
        F[:, 0, 0], F[:, 1, 1], F[:, 2, 2] = 1 / (lt * lz), lt, lz
        F[:, 1, 2] = rng.uniform(-0.3, 0.3, n) * lt
        first = level_energy(response, 1)(F, n0, mat)
        lost = first.q < 0
        q1 = acoustic_minimum(F, first.C)[0] / mat.mu
        still = lost & (q1 < -1e-6)
        gain = []
        if np.any(still):
            second = level_energy(response, 2)(F[still], n0, mat)
            gain = (first.W[still] - second.W) / mat.mu
        out.append({"sample": sample, "states": n, "nonelliptic": int(lost.sum()),
                    "first_order_not_enough": int(still.sum()),
                    "q1_min": float(q1[lost].min()) if np.any(lost) else math.nan,
                    "gain_max": float(np.max(gain)) if len(gain) else 0.0,
                    "gain_mean": float(np.mean(gain)) if len(gain) else 0.0,
                    "drop_first_max": float(np.max(first.W_unrelaxed - first.W) / mat.mu)})
        print(out[-1], flush=True)
    return out


def _observables(rows: list[dict], jump_kPa, main: dict | None) -> dict:
    """First jump pressure, largest contraction, largest diameter strain (over the states under
    pressure control and the landed ones) and the twist reversal of the main snap (deg)."""
    kept = [r for r in rows if r.get("path") in ("pressure", "relaxation")]
    L = [r["length_strain"] for r in kept]
    D = [r["diameter_strain"] for r in kept]
    before = None
    if main:  # the twist at the branch's end before the main snap, and after it
        at = [r for r in rows if r.get("path") in ("pressure", "relaxation")]
        k = next(i for i, r in enumerate(at) if r["pressure_kPa"] == main["pressure_kPa"])
        before = at[k]["twist_deg"]
    return {"jump_kPa": jump_kPa, "contraction": -min(L), "diameter": max(D),
            "reversal_deg": (main["twist_deg"] - before) if main and before is not None
            else math.nan}


def kinds_rows() -> list[dict]:
    """The model kinds with both energies beside the experiment: the membrane and thick-wall
    models run here (seconds), the axisymmetric runs from this study's finest cached level."""
    from clce_fem.model import presets

    out = []
    for sample in SAMPLES:
        for e in RELAXATIONS:
            for kind in ("membrane", "thickwall"):
                run = inflate(make_case(sample, relaxation=e), kind)
                first = next((j["pressure_kPa"] for j in run.jumps if j.get("snap", True)),
                             math.nan)
                rows = [{**r, "path": "pressure"} for r in run.rows]
                out.append({"sample": sample, "kind": kind, "relaxation": e,
                            **_observables(rows, first, main_jump(rows) if run.jumps else None)})
            for level in reversed(LEVELS):
                rows = vlib.read_table(run_name(sample, level, e))
                if rows:
                    m = snap_of(sample, level, e)
                    out.append({"sample": sample, "kind": f"axisymmetric ({level})",
                                "relaxation": e, **_observables(
                                    rows, m["pressure_kPa"] if m else math.nan, m)})
                    break
        obs = presets.OBSERVATIONS["twisted" if sample == "twisted18" else sample]
        out.append({"sample": sample, "kind": "experiment", "relaxation": "",
                    "jump_kPa": obs.get("p_jump_kPa", math.nan),
                    "contraction": obs.get("max_contraction",
                                           obs.get("contraction_after_jump", math.nan)),
                    "diameter": obs.get("max_diameter_strain",
                                        obs.get("diameter_strain_final", math.nan)),
                    "reversal_deg": obs.get("twist_reversal_deg", math.nan)})
    return out


def snap_of(sample: str, level: str, relaxation: str) -> dict | None:
    """:func:`main_jump` of a cached run, or None where the run recorded no snap."""
    summary = vlib.read_table(run_name(sample, level, relaxation) + "_summary") or []
    if not summary or not summary[0].get("jumps"):
        return None
    return main_jump(vlib.read_table(run_name(sample, level, relaxation)) or [])


def main_jump(rows: list[dict]) -> dict | None:
    """The run's main snap from its states: of the consecutive pressure-controlled or landed
    states less than 1 kPa apart (a branch's end and the state it lands in: at the maximum the
    path found, or 1% above the branch's end after the damped flow), the pair with the largest
    change of diameter; the branch end's pressure and the landing state."""
    states = [r for r in rows if r.get("path") in ("pressure", "relaxation")]
    pairs = [(a, b) for a, b in zip(states[:-1], states[1:], strict=True)
             if abs(a["pressure_kPa"] - b["pressure_kPa"]) < 1.0]
    if not pairs:
        return None
    a, b = max(pairs, key=lambda ab: abs(ab[1]["diameter_strain"] - ab[0]["diameter_strain"]))
    if abs(b["diameter_strain"] - a["diameter_strain"]) < 0.05:  # no snap: close steps only
        return None
    return {"pressure_kPa": a["pressure_kPa"], **{k: b[k] for k in
            ("length_strain", "diameter_strain", "twist_deg")}}


def on_levels(rows: list[dict]) -> dict[float, dict]:
    """The pressure-controlled states of a run on the programme's levels (whole kPa), stable
    or not (the pointwise energy's states past its snap are unstable in some wavenumber)."""
    out = {}
    for r in rows:
        P = r["pressure_kPa"]
        if r.get("path") == "pressure" and abs(P - round(P)) < 1e-6 and P % 10 == 0:
            out[round(P)] = r
    return out


def level_differences(sample: str, relaxation: str, levels=LEVELS) -> list[dict]:
    """Between successive levels: the first jump pressure's change and the largest change of
    the curves over the pressure levels both runs reach (strains in %, twist in deg)."""
    out = []
    for a, b in zip(levels[:-1], levels[1:], strict=True):
        ra, rb = (vlib.read_table(run_name(sample, lv, relaxation)) for lv in (a, b))
        if not ra or not rb:
            continue
        la, lb = on_levels(ra), on_levels(rb)
        common = sorted(set(la) & set(lb))
        row = {"sample": sample, "relaxation": relaxation, "levels": f"{a}->{b}",
               "pressures": len(common)}
        for key, scale in (("length_strain", 100), ("diameter_strain", 100), ("twist_deg", 1)):
            d = [abs(la[P][key] - lb[P][key]) * scale for P in common]
            row[f"d_{key}"] = max(d) if d else math.nan
        ja, jb = snap_of(sample, a, relaxation), snap_of(sample, b, relaxation)
        row["d_jump_kPa"] = (abs(ja["pressure_kPa"] - jb["pressure_kPa"]) if ja and jb
                             else math.nan)
        row["d_landing_diameter"] = (abs(ja["diameter_strain"] - jb["diameter_strain"]) * 100
                                     if ja and jb else math.nan)
        out.append(row)
    return out


def compute(samples, levels, relaxations, rerun: bool = False) -> None:
    for sample in samples:
        for relaxation in relaxations:
            for level in levels:
                done = vlib.read_table(run_name(sample, level, relaxation) + "_summary")
                if rerun or not done or done[0]["status"].startswith("interrupted"):
                    one_run(sample, level, relaxation)
    vlib.write_table("relaxation", summaries())


def figure() -> str:
    """The twisted sample's diameter and twist against pressure on every level, both
    energies (``figures/v_relaxation.png``); "" without the cached runs."""
    plt = vlib.pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(9, 6), sharex=True)
    drawn = False
    for col, relaxation in enumerate(RELAXATIONS):
        for k, level in enumerate(LEVELS):
            rows = vlib.read_table(run_name("twisted18", level, relaxation))
            if not rows:
                continue
            drawn = True
            P = [r["pressure_kPa"] for r in rows]
            for ax, key, scale in ((axes[0, col], "diameter_strain", 100),
                                   (axes[1, col], "twist_deg", 1)):
                ax.plot(P, [r[key] * scale for r in rows], lw=1, color=f"C{k}", label=level)
        axes[0, col].set_title(f"twisted18, axisymmetric, relaxation {relaxation}", fontsize=9)
        axes[1, col].set_xlabel("pressure (kPa)")
    if not drawn:
        plt.close(fig)
        return ""
    axes[0, 0].set_ylabel("diameter strain (%)")
    axes[1, 0].set_ylabel("twist (deg)")
    axes[0, 0].legend(fontsize=7, title="meridian level", title_fontsize=7)
    vlib.savefig(fig, "relaxation")
    return vlib.figure_link("relaxation", "The twisted sample on four meridian levels with the "
                            f"pointwise energy (left) and the relaxed one (right): `{COMMAND}`.")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the twisted sample, coarse only")
    ap.add_argument("--reuse", action="store_true", help="only redraw from the cached tables")
    ap.add_argument("--rerun", action="store_true", help="recompute runs already cached")
    ap.add_argument("--samples", default=",".join(SAMPLES))
    ap.add_argument("--levels", default=",".join(LEVELS))
    ap.add_argument("--relaxations", default=",".join(RELAXATIONS))
    args = ap.parse_args(argv)
    samples, levels = args.samples.split(","), args.levels.split(",")
    if args.quick:
        samples, levels = ["twisted18"], ["coarse"]
    if not args.reuse:
        compute(samples, levels, args.relaxations.split(","), args.rerun)
        vlib.write_table("relaxation_kinds", kinds_rows())
        if args.rerun or vlib.read_table("relaxation_second") is None:
            vlib.write_table("relaxation_second", second_level_rows(8 if args.quick else 40))
    figure()
    for sample in SAMPLES:
        for relaxation in RELAXATIONS:
            for row in level_differences(sample, relaxation):
                print(row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
