"""Nonlinear solver variants on the twisted fibre's hardest load steps.

The twisted fibre (paper material, alpha = 0.05) costs Newton up to 12 iterations per load step
where the circumferential fibre takes at most 6 (``RESULTS.md`` section 2). The residual
histories alternate (``1.4e1, 1.4e1, 4.6, 1.7, 2.7, 0.68, 3.3, ...``) before they converge
quadratically: the linearisation of the relaxed energy holds only over small increments, where
the helix samples' directors rotate fast with the strain. This benchmark asks whether another
nonlinear solver around the same consistent Jacobian and the same MUMPS LU does better than
the package's ``newtonls`` + ``basic`` line search:

* ``newtonls`` with the ``bt`` (backtracking) and ``cp`` (critical point) line searches;
* ``newtontr``, Newton with a trust region;
* ``ngmres`` and ``anderson``: nonlinear GMRES and Anderson mixing over the last iterates,
  each preconditioned on the right by one Newton step (``-npc_snes_type newtonls
  -npc_snes_max_it 1``), meant to damp such oscillating Newton sequences.

Then the package's own load stepping to 40 kPa (adaptive steps, secant predictor, step cuts)
with the package's solver and with ``ngmres(newton)``: what the whole path costs.

Plain steps (no predictor): the tip load at 0 kPa from the reference state, then 10 and 20 kPa,
each from the state the package's own solver converged to at the previous level (with halved
sub-steps where its plain step fails), so every variant, the package's included, solves the
same three problems from the same states. Counted per step:
outer iterations, Jacobian assemblies (one LU factorisation and solve each), residual
evaluations; the time is a ratio to the package's solver in the same process.

    PYTHONPATH=. python -m benchmarks.bench_snes [--mesh coarse] [--max-it 30] [--json F]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

#: Variant name -> (outer SNES type, line search of newtonls or None, one-Newton-step NPC).
VARIANTS: dict[str, tuple[str, str | None, bool]] = {
    "newtonls + basic (package)": ("newtonls", "basic", False),
    "newtonls + bt": ("newtonls", "bt", False),
    "newtonls + cp": ("newtonls", "cp", False),
    "newtontr": ("newtontr", None, False),
    "ngmres(newton)": ("ngmres", None, True),
    "anderson(newton)": ("anderson", None, True),
}
PACKAGE = "newtonls + basic (package)"
LEVELS = (0.0, 10.0, 20.0)
#: The variants also run along the package's whole load stepping, to PATH_PMAX (kPa).
PATH_VARIANTS = (PACKAGE, "ngmres(newton)")
PATH_PMAX = 40.0


def configure(pb, variant: str, counts: dict) -> None:
    """Make ``pb``'s SNES the ``variant``, with its callbacks counted in ``counts``."""
    snes = pb.snes
    res, jac = pb._residual, pb._jacobian

    def residual(s, x, b):
        counts["residuals"] += 1
        res(s, x, b)

    def jacobian(s, x, A, P):
        counts["jacobians"] += 1
        jac(s, x, A, P)

    snes.setFunction(residual, pb.b)
    snes.setJacobian(jacobian, pb.A, pb.A)
    kind, line_search, npc = VARIANTS[variant]
    snes.setType(kind)
    if line_search:
        snes.getLineSearch().setType(line_search)
    if npc:  # one Newton step (basic line search, the same LU) as the right preconditioner
        inner = snes.getNPC()
        inner.setType("newtonls")
        inner.getLineSearch().setType("basic")
        inner.setTolerances(max_it=1)
        ksp = inner.getKSP()
        ksp.setType("preonly")
        ksp.getPC().setType("lu")
        ksp.getPC().setFactorSolverType(pb.opts.linear_solver)


def run(mesh: str, max_it: int) -> dict:
    """Every variant on the twisted fibre's plain steps :data:`LEVELS` on ``mesh``."""
    from mpi4py import MPI  # noqa: F401  (before dolfinx and petsc4py)

    from clce_fem.fem import gmshmesh as geo
    from clce_fem.fem.fibre import FibreProblem, SolverOptions
    from validation.vlib import pointwise_case

    case = pointwise_case("twisted", pmax=LEVELS[-1], dp=10.0)
    fibre = geo.build_mesh(case.geometry, mesh)
    opts = SolverOptions(max_it=max_it)
    package = FibreProblem(case, fibre, opts)  # the converged state at every level
    states, last = [], 0.0
    for P in LEVELS:
        target = P
        while True:  # the package's solver, with halved sub-steps where a step fails
            ok, _, reason = package.solve(target)
            if ok:
                package.commit()
                last = target
                if target == P:
                    break
                target = P
            elif target - last < 0.1:
                raise SystemExit(f"the package's solver failed below {target:g} kPa ({reason})")
            else:
                target = 0.5 * (last + target)
        states.append((package.w.x.array.copy(), package.directors_converged.copy()))
    package.snes.destroy()
    out = {"mesh": mesh, "max_it": max_it, "levels": list(LEVELS), "variants": {}}
    for variant in VARIANTS:
        counts = {"residuals": 0, "jacobians": 0}
        pb = FibreProblem(case, fibre, opts)
        configure(pb, variant, counts)
        steps = []
        for k, P in enumerate(LEVELS):
            if k > 0:  # start from the package's converged state at the previous level
                pb.w.x.array[:] = states[k - 1][0]
                pb.w.x.scatter_forward()
                pb.directors_converged[:] = states[k - 1][1]
            c0 = dict(counts)
            t0 = time.perf_counter()
            ok, its, reason = pb.solve(P)
            steps.append({"pressure": P, "ok": bool(ok), "its": int(its), "reason": reason,
                          "wall_s": time.perf_counter() - t0,
                          **{key: counts[key] - c0[key] for key in counts}})
        out["variants"][variant] = steps
        pb.snes.destroy()
        print(f"{variant}: " + ", ".join(
            f"{s['pressure']:g} kPa {s['its']} its"
            + ("" if s["ok"] else f" (FAILED {s['reason']})") for s in steps), flush=True)
    out["paths"] = {v: path(fibre, opts, v) for v in PATH_VARIANTS}
    return out


def path(fibre, opts, variant: str) -> dict:
    """The package's own load stepping (:class:`~clce_fem.solvers.inflation.Inflation`: adaptive
    steps, secant predictor, step cuts, no stability check) to :data:`PATH_PMAX` with ``variant``:
    converged and failed SNES solves, outer iterations and Jacobians in all, wall time."""
    from clce_fem.fem.fibre import FibreProblem
    from clce_fem.solvers.inflation import Inflation, StepControl
    from validation.vlib import pointwise_case

    case = pointwise_case("twisted", pmax=PATH_PMAX, dp=10.0)
    pb = FibreProblem(case, fibre, opts)
    counts = {"residuals": 0, "jacobians": 0}
    configure(pb, variant, counts)
    solves, solve = [], pb.solve

    def logged(pressure):
        res = solve(pressure)
        solves.append({"pressure": float(pressure), "ok": bool(res[0]), "its": int(res[1])})
        return res

    pb.solve = logged
    t0 = time.perf_counter()
    result = Inflation(pb, None, StepControl(stability=False), progress=None).run()
    rec = {"status": result.status, "wall_s": time.perf_counter() - t0, "solves": solves,
           "its": sum(x["its"] for x in solves), "failed": sum(not x["ok"] for x in solves),
           "max_its": max((x["its"] for x in solves if x["ok"]), default=0), **counts}
    pb.snes.destroy()
    print(f"{variant}, package stepping to {PATH_PMAX:g} kPa: {rec['status']}, {rec['its']} its, "
          f"{rec['jacobians']} Jacobians, {rec['failed']} failed solves", flush=True)
    return rec


def path_table(out: dict) -> str:
    """Markdown table of the whole-path runs."""
    paths = out.get("paths", {})
    if not paths:
        return ""
    base = paths[PACKAGE]["wall_s"]
    rows = [f"| solver, package stepping 0 -> {PATH_PMAX:g} kPa | status | outer its | max its "
            "per converged solve | Jacobians | residuals | failed solves | time / package |",
            "|---|---|---:|---:|---:|---:|---:|---:|"]
    for variant, r in paths.items():
        rows.append(f"| {variant} | {r['status']} | {r['its']} | {r['max_its']} | "
                    f"{r['jacobians']} | {r['residuals']} | {r['failed']} | "
                    f"{r['wall_s'] / base:.2f} |")
    return "\n".join(rows)


def table(out: dict) -> str:
    """Markdown table of :func:`run`'s result."""
    base = sum(s["wall_s"] for s in out["variants"][PACKAGE])
    head = ("| solver | " + " | ".join(f"{P:g} kPa: its / Jacobians / residuals"
                                       for P in out["levels"])
            + " | time / package |")
    rows = [head, "|---|" + "---:|" * (len(out["levels"]) + 1)]
    for variant, steps in out["variants"].items():
        cells = [f"{s['its']} / {s['jacobians']} / {s['residuals']}"
                 + ("" if s["ok"] else f" (failed: {s['reason']})") for s in steps]
        rows.append(f"| {variant} | " + " | ".join(cells)
                    + f" | {sum(s['wall_s'] for s in steps) / base:.2f} |")
    return "\n".join(rows)


def heading(out: dict) -> str:
    return (f"Twisted fibre, {out['mesh']} mesh, plain steps "
            f"{', '.join(f'{P:g}' for P in out['levels'])} kPa (each from the package's "
            f"converged state), at most {out['max_it']} iterations:")


def verdict(out: dict) -> str:
    """Which variants beat the package's solver: fewer Jacobians on the steps both converge,
    or a step converged that the package's solver fails."""
    pkg = out["variants"][PACKAGE]
    lines = []
    for variant, steps in out["variants"].items():
        if variant == PACKAGE:
            continue
        both = [(a, b) for a, b in zip(pkg, steps, strict=True) if a["ok"] and b["ok"]]
        rescued = [b["pressure"] for a, b in zip(pkg, steps, strict=True)
                   if b["ok"] and not a["ok"]]
        lost = [b["pressure"] for a, b in zip(pkg, steps, strict=True) if a["ok"] and not b["ok"]]
        jac = (sum(b["jacobians"] for _, b in both), sum(a["jacobians"] for a, _ in both))
        lines.append(f"- {variant}: " + (f"{jac[0]} Jacobians against the package's {jac[1]} "
                                          f"on the {len(both)} step(s) both converge"
                                          if both else "no step converged by both")
                     + (f"; converges where the package's fails: {rescued} kPa" if rescued
                        else "")
                     + (f"; fails where the package's converges: {lost} kPa" if lost else ""))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", default="coarse", help="mesh level (coarse, default, ...)")
    ap.add_argument("--max-it", type=int, default=30,
                    help="Newton iterations allowed per step (>= 1)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    from clce_fem.fem.mesh import level_names

    if args.mesh not in level_names():
        ap.error(f"--mesh {args.mesh}: unknown; allowed {', '.join(level_names())}")
    if args.max_it < 1:
        ap.error(f"--max-it {args.max_it} is out of range: allowed >= 1")
    out = run(args.mesh, args.max_it)
    print()
    print(heading(out))
    print(table(out))
    print()
    print(verdict(out))
    print()
    print(path_table(out))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
