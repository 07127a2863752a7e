"""RESULTS.md's section on the field files (``bench_fields.py``): VTKHDF against XDMF."""

from __future__ import annotations


def section_fields(r: dict) -> list[str]:
    """Size on disk and write time per step of the two field formats, same states."""
    L = ["## Field files: VTKHDF beside XDMF", "",
         f"`{r['command']}` on {r['date']} ({r['ranks']} rank(s); load average "
         f"{r['load'][0]:.1f}). The same states written to both files in one process; times "
         "per step without opening the files (which writes the mesh).", "",
         "| case | cells | nodes | steps | XDMF + h5 (MB) | VTKHDF (MB) | size VTKHDF / XDMF "
         "| XDMF (ms/step) | VTKHDF (ms/step) | time VTKHDF / XDMF |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for row in r["rows"]:
        b, t = row["bytes"], row["s_per_step"]
        L.append(f"| {row['case']} | {row['cells']} | {row['nodes']} | {row['steps']} | "
                 f"{b['xdmf'] / 1e6:.2f} | {b['vtkhdf'] / 1e6:.2f} | "
                 f"{b['vtkhdf'] / b['xdmf']:.2f} | {1e3 * t['xdmf']:.1f} | "
                 f"{1e3 * t['vtkhdf']:.1f} | {t['vtkhdf'] / t['xdmf']:.2f} |")
    ms = [1e3 * row["s_per_step"]["vtkhdf"] for row in r["rows"]]
    L += ["", "Both files are kept: the VTKHDF opens as it is in `pyvista.read` and ParaView "
          "(all steps, each step's pressure as field data), the XDMF in ParaView's XDMF "
          f"reader and meshio. The VTKHDF costs {min(ms):.0f}-{max(ms):.0f} ms per step "
          "whatever the mesh (many small HDF5 appends), small beside a solver step.", ""]
    return L
