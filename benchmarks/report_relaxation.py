"""RESULTS.md's section on the relaxed (laminate) energy (``bench_relaxation.py``): the local
solver's cost per material update and the whole programmes, both energies in one process."""

from __future__ import annotations


def section_relaxation(r: dict) -> list[str]:
    """The update costs, then per sample both programmes and their ratios."""
    u = r["updates"]
    none, lam = u["none"], u["laminate"]
    L = ["## The relaxed energy: its local solver and whole programmes", "",
         f"`{r['command']}`, axisymmetric, meridian level `{r['mesh']}`, both energies one "
         "after the other in one process. **Material update** at the twisted sample's 50 kPa "
         f"state ({u['laminated']} of its {u['points']} fibre points laminated), median of "
         "interleaved repeats, every local problem solved again from the converged "
         "laminates (what a Newton iteration pays):", "",
         "| update | pointwise | relaxed | relaxed / pointwise |", "|---|---|---|---|"]
    for key, label in (("residual_s", "residual (stress)"),
                       ("jacobian_s", "Jacobian (stress and tangent)")):
        L.append(f"| {label} | {1e3 * none[key]:.1f} ms | {1e3 * lam[key]:.1f} ms | "
                 f"{lam[key] / none[key]:.1f} |")
    L += ["", "**Whole programmes** (paper's samples, to the end of their pressure ranges):",
          "", "| sample | energy | status | last (kPa) | jumps (kPa) | states | Newton its | "
          "its / state | time |", "|---|---|---|---|---|---|---|---|---|"]
    for name, both in r["programmes"].items():
        for e in ("none", "laminate"):
            p = both[e]
            jumps = ", ".join(f"{j:g}" for j in p["jumps"]) or "none"
            L.append(f"| {name} | {e} | {p['status']} | {p['last_kPa']:g} | {jumps} | "
                     f"{p['states']} | {p['newton_its']} | {p['its_per_state']:g} | "
                     f"{p['wall_s']:.1f} s |")
    L += ["", "| sample | time relaxed / pointwise | Newton its relaxed / pointwise |",
          "|---|---|---|"]
    for name, both in r["programmes"].items():
        a, b = both["laminate"], both["none"]
        L.append(f"| {name} | {a['wall_s'] / b['wall_s']:.2f} | "
                 f"{a['newton_its'] / max(b['newton_its'], 1):.2f} |")
    return L + [""]
