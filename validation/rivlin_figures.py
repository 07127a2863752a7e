"""Item 1's figures (``figures/v_rivlin.png``: pressure curve and errors against the exact
solution; ``figures/v_rivlin_convergence.png``: errors against the element size), from the
cached tables."""

from __future__ import annotations

from clce_fem.reduced.rivlin import Tube
from validation import vlib
from validation.rivlin_tube import QUANTITIES, TARGET_REL_ERR, compare, convergence, tube_case


def figures(tables: dict[str, list[dict]], tube: Tube) -> dict:
    """Draw the pressure curve and the convergence plot; returns the fitted rates."""
    plt = vlib.pyplot()
    g = tube_case(1.0, 1.0).geometry
    a_lim, p_lim = tube.limit_point()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    a = [g.rin + (a_lim - g.rin) * k / 200 for k in range(1, 201)]
    axes[0].plot([x / g.rin for x in a], [tube.path_pressure(x) for x in a], "k-",
                 label="exact (Rivlin)")
    axes[0].plot(a_lim / g.rin, p_lim, "kx", ms=9, label="limit point")
    for k, (level, rows) in enumerate(tables.items()):
        c = compare(rows, tube)
        axes[0].plot([1 + r["inner_diameter_strain"] for r in rows],
                     [r["pressure_kPa"] for r in rows], "o", ms=4, mfc="none", color=f"C{k}",
                     label=f"3D {level}")
        for j, (key, _lab) in enumerate(QUANTITIES[:2]):
            axes[1 + j].semilogy([r["p_fraction"] for r in c], [r[f"err_{key}"] for r in c],
                                 "o-", ms=3, color=f"C{k}", label=level)
    axes[0].set_xlabel("a / Rin (inner radius ratio)")
    axes[0].set_ylabel("pressure (kPa)")
    axes[0].legend(fontsize=8)
    for j, (_, lab) in enumerate(QUANTITIES[:2]):
        axes[1 + j].axhline(TARGET_REL_ERR, color="k", ls=":", lw=1, label="target 0.5%")
        axes[1 + j].set_xlabel("P / P_limit")
        axes[1 + j].set_ylabel(f"relative error of {lab}")
        axes[1 + j].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle("3D neo-Hookean closed tube vs Rivlin's exact solution (mid-length, far field)",
                 fontsize=10)
    fig.tight_layout()
    vlib.savefig(fig, "rivlin")

    by_geometry = {geometry: convergence(tables, tube, geometry)
                   for geometry in ("straight", "curved")}
    rates = by_geometry["straight"]
    fig, ax = plt.subplots(figsize=(10, 5))
    labels = dict((*QUANTITIES, ("pressure_residual", "pressure resid."),
                   ("J_err_mid_max", "max abs(J-1), mid-third")))
    for geometry, style in (("straight", "-"), ("curved", "--")):
        for j, ((key, frac), (rate, hs, es)) in enumerate(by_geometry[geometry].items()):
            ax.loglog(hs, es, "os^dv"[j % 5] + style, color=f"C{j}",
                      mfc="none" if geometry == "curved" else None,
                      label=f"{labels[key]} at {frac:g} P_lim, {geometry}: rate {rate:.2f}")
    if rates:
        h0 = max(rates[next(iter(rates))][1])
        e0 = max(max(v[2]) for v in rates.values())
        hh = [h0, h0 / 2]
        ax.loglog(hh, [e0 * (x / h0) ** 2 for x in hh], "k:", label="slope 2")
    ax.set_xlabel("h = wall / n_wall (mm)")
    ax.set_ylabel("relative error")
    ax.grid(alpha=0.3, which="both")
    if rates:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    ax.set_title("mesh convergence vs Rivlin (neo-Hookean tube); solid: straight-sided, "
                 "dashed: curved", fontsize=9)
    fig.tight_layout()
    vlib.savefig(fig, "rivlin_convergence")
    return by_geometry
