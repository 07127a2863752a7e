# # Through a snap by volume: a Gent tube, its bulge and its landing state
#
# A pressurised tube whose pressure-volume curve has a maximum snaps: at the maximum the
# pressure-controlled experiment jumps to a far, more inflated state at the same pressure. Where
# it lands lies further along the equilibrium path, past its unstable, descending part, and a
# syringe pump that prescribes the **enclosed volume** instead of the pressure follows that path
# continuously. This demo inflates the neo-Hookean tube with Gent's finite extensibility (the
# longitudinal fibre's geometry, `r = 1`, `alpha = 0`, `mu = 350` kPa, `Jm = 30`, no tip load)
# both ways with the axisymmetric solver and draws them beside the thick-wall model:
#
# * **pressure control** (`--control pressure`, the default), with the default way past a
#   pressure maximum, `--snap path`: the path is followed in volume (the pressure is the
#   volume's Lagrange multiplier) until the pressure is back up at the maximum on a stable
#   branch; that is the landing state, recorded as a jump;
# * **volume control** (`--control volume`): the whole path from rest, through the maximum,
#   along the plateau where a bulge forms and travels along the tube, up the stiff branch
#   of the finite extensibility, without a jump.
#
# The bulge travels at the **Maxwell pressure** of the uniform tube's pressure-volume curve,
# where the areas it cuts off above and below are equal (`clce_fem.reduced.maxwell`). Units: mm,
# kPa, mm^3.
#
# Usage:
#
#     python demos/volume.py [--jm 30] [--mesh coarse] [--length 12] [--output runs/volume]
#
# Files in the output folder: the two run folders `pressure/` and `volume/` (as every
# `clce-fem inflate` run writes them) and `paths.png`: pressure against the enclosed volume,
# the volume-controlled path, the pressure-controlled states and their jump, the Maxwell pressure.

import argparse
import sys
from pathlib import Path

import clce_fem
from clce_fem.reduced.maxwell import maxwell_pressure
from clce_fem.solvers.control import StepControl

# ## The tube and its two runs
#
# `clce_fem.inflate` runs either; only the stepping's `control` differs. The mesh level and the
# tube's length are options: a short, coarse tube takes seconds.


def runs(jm: float, mesh: str, length: float, out: Path) -> tuple:
    case = clce_fem.make_case("longitudinal", r=1.0, alpha=0.0, mu=350.0, energy="gent", jm=jm,
                              tip_load=False, length=length, pmax=200.0, dp=20.0)
    by_pressure = clce_fem.inflate(case, "axisymmetric", mesh, out / "pressure", progress=None)
    by_volume = clce_fem.inflate(case, "axisymmetric", mesh, out / "volume", progress=None,
                                 control=StepControl(control="volume"))
    return case, by_pressure, by_volume


# ## The picture
#
# Pressure against the enclosed volume over the unloaded one: the volume-controlled path, the
# pressure-controlled states with the jump from the maximum to the landing state, and the
# Maxwell pressure of the thick-wall model.


def draw(by_pressure, by_volume, maxwell: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v0 = by_volume.rows[0]["volume_mm3"]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot([r["volume_mm3"] / v0 for r in by_volume.rows],
            [r["pressure_kPa"] for r in by_volume.rows], ".-", ms=3, lw=1,
            label="volume control: the whole path")
    steps = [r for r in by_pressure.rows if r["path"] == "pressure"]
    ax.plot([r["volume_mm3"] / v0 for r in steps], [r["pressure_kPa"] for r in steps], "o",
            mfc="none", label="pressure control: its states")
    for jump in by_pressure.jumps:
        ax.annotate("", xy=(jump["to"]["volume_mm3"] / v0, jump["to_pressure_kPa"]),
                    xytext=(jump["from"]["volume_mm3"] / v0, jump["pressure_kPa"]),
                    arrowprops={"arrowstyle": "->", "ls": ":"})
    ax.axhline(maxwell["pressure_kPa"], color="k", ls=":", lw=1,
               label=f"thick wall: Maxwell pressure {maxwell['pressure_kPa']:.1f} kPa")
    ax.set_xscale("log")
    ax.set_xlabel("enclosed volume / unloaded volume")
    ax.set_ylabel("pressure (kPa)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="A Gent tube through its snap, by pressure and by "
                                 "volume")
    ap.add_argument("--jm", type=float, default=30.0, help="Gent's limit Jm (default 30)")
    ap.add_argument("--mesh", default="coarse", help="axisymmetric mesh level (default coarse)")
    ap.add_argument("--length", type=float, default=12.0, help="tube length, mm (default 12)")
    ap.add_argument("--output", default="runs/volume", help="output folder")
    args = ap.parse_args(argv)
    out = Path(args.output)
    try:
        case, by_pressure, by_volume = runs(args.jm, args.mesh, args.length, out)
    except clce_fem.ParameterError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    maxwell = maxwell_pressure(case)
    for jump in by_pressure.jumps:
        print(f"pressure control: snap at {jump['pressure_kPa']:.2f} kPa, landed by the "
              f"{jump.get('method')} (diameter strain {jump['from']['diameter_strain']:+.3f} -> "
              f"{jump['to']['diameter_strain']:+.3f})")
    print(f"volume control: {by_volume.status}, {len(by_volume.rows)} states, no jump; "
          f"the thick wall's Maxwell pressure {maxwell['pressure_kPa']:.2f} kPa")
    draw(by_pressure, by_volume, maxwell, out / "paths.png")
    print(f"figure: {out / 'paths.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
