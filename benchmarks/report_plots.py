"""The figures of RESULTS.md: the per-iteration split of section 1, the residual histories of
section 2 and the cost per Newton iteration against dofs of section 4."""

from __future__ import annotations

from pathlib import Path

from benchmarks.report_package import lagged_threshold
from benchmarks.report_scaling import large_rows, step_numbers


def _save(fig, fig_dir: Path, name: str) -> str:
    """Write and close a figure; its path as RESULTS.md links it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(fig_dir / name, dpi=120)
    plt.close(fig)
    return f"figures/{name}"


def _newton_split(rr: dict, fig_dir: Path) -> str:
    """Stacked bars of the time per Newton iteration, LCE and neo-Hookean, per setup."""
    import matplotlib.pyplot as plt

    labels, parts = [], {k: [] for k in ("assembly", "update", "linear", "other")}
    for lab in ("before", "package", "proposed"):
        if lab not in rr:
            continue
        for who in ("lce", "neo_hookean"):
            labels.append(f"{'LCE' if who == 'lce' else 'NH'}\n{lab}")
            for k in parts:
                parts[k].append(rr[lab]["median"][who][k])
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    bottom = [0.0] * len(labels)
    for k, vals in parts.items():
        ax.bar(labels, vals, bottom=bottom, label=k)
        bottom = [b + v for b, v in zip(bottom, vals, strict=True)]
    ax.set_ylabel("s per Newton iteration")
    ax.set_title("Newton iteration split (coarse mesh, 2 shared cores)")
    ax.legend()
    return _save(fig, fig_dir, "newton_split.png")


def _newton_histories(its: list, fig_dir: Path) -> str:
    """Residual histories per fibre: the plain steps, else the package stepping's solves."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(its), figsize=(5.5 * len(its), 3.8), squeeze=False)
    for ax, it in zip(axes[0], its, strict=True):
        for label, style in (("consistent", "-o"), ("frozen", "--x")):
            if label not in it:
                continue
            for k, step in enumerate(it[label]["steps"][:4]):
                ax.semilogy(step["history"], style, ms=3, color=f"C{k}",
                            label=f"{label}, {step['pressure']:g} kPa step")
        if "consistent" not in it:  # no plain steps: the package stepping's solves
            st = it["stepping"]
            for k, (h, sv) in enumerate(zip(st["residual_histories"], st["solves"],
                                            strict=False)):
                if k < 10:
                    ax.semilogy(h, "-o" if sv["ok"] else ":x", ms=3, color=f"C{k}",
                                label=f"to {sv['pressure']:.4g} kPa"
                                + ("" if sv["ok"] else " (failed)"))
        ax.set_xlabel("Newton iteration")
        ax.set_ylabel("residual norm")
        ax.set_title(f"{it['alignment']} fibre, coarse mesh"
                     + ("" if it.get("alpha_is_paper", True) else f", alpha {it['alpha']:g}"))
        ax.legend(fontsize=7)
    return _save(fig, fig_dir, "newton_histories.png")


def _scaling(results: dict, fig_dir: Path) -> str:
    """Cost per Newton iteration against dofs: the split and each solver's model (part
    sizes), whole load steps (part large), the package's threshold and 2 MPI ranks."""
    import matplotlib.pyplot as plt

    sz = results["sizes"]["sizes"]
    xs = [s["dofs"] for s in sz]
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for k, style in (("total", "-o"), ("assembly", "-s"), ("update", "-^"),
                     ("linear", "-v")):
        ax.loglog(xs, [s["newton"][k] for s in sz], style,
                  label=f"{k} (MUMPS LU)" if k != "total" else "per Newton it, MUMPS LU")
    for k, style in (("mumps_ldlt", ":d"), ("gmres_lagged_lu", ":p")):
        ax.loglog(xs, [s["per_iteration_model"][k] for s in sz], style,
                  label=f"per Newton it, {k}")
    fsx = [s["dofs"] for s in sz if "fieldsplit_gamg" in s["per_iteration_model"]]
    if fsx:
        ax.loglog(fsx, [s["per_iteration_model"]["fieldsplit_gamg"] for s in sz
                        if "fieldsplit_gamg" in s["per_iteration_model"]], "x:",
                  label="per Newton it, fieldsplit-GAMG")
    big = large_rows(results)
    if big:
        for key, style, lab in (("it_lu", "-o", "MUMPS LU"),
                                ("it_lag", "-p", "GMRES + lagged LU")):
            ax.loglog([s["dofs"] for s in big], [step_numbers(s)[key] for s in big],
                      style, mfc="none", ms=9, lw=2,
                      label=f"whole load steps, {lab} (s / Newton it)")
        thr = lagged_threshold()
        if thr:
            ax.axvline(thr, color="0.5", ls="--", lw=1)
            ax.text(thr * 1.05, ax.get_ylim()[0] * 1.5, "package: lagged LU from here",
                    fontsize=7, color="0.3", rotation=90)
    if "mpi2" in results:
        s = results["mpi2"]["sizes"][0]
        ax.loglog([s["dofs"]], [s["newton"]["total"]], "k*", ms=10,
                  label="per Newton it, 2 MPI ranks")
    ax.set_xlabel("dofs (P2-P1)")
    ax.set_ylabel("s")
    ax.set_title("LCE fibre: cost per Newton iteration (2 shared cores)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, fig_dir, "scaling.png")


def plots(results: dict, fig_dir: Path) -> dict[str, list[str]]:
    """Draw the figures the results allow into ``fig_dir``; per section key (``ratio``,
    ``iterations``, ``sizes``) the figures' paths as RESULTS.md links them."""
    import matplotlib

    matplotlib.use("Agg")

    fig_dir.mkdir(parents=True, exist_ok=True)
    figs: dict[str, list[str]] = {}
    if "ratio" in results:
        figs["ratio"] = [_newton_split(results["ratio"]["ratio"], fig_dir)]
    if "iterations" in results:
        figs["iterations"] = [_newton_histories(results["iterations"]["iterations"], fig_dir)]
    if "sizes" in results:
        figs["sizes"] = [_scaling(results, fig_dir)]
    return figs
