"""Sections 6 to 8 of RESULTS.md, each one script's output: the scripts whose printed
table the report quotes verbatim (``bench_reduced.py``, ``bench_kernel.py``,
``bench_linesearch.py``), form compilation (``bench_scaling.py --part jit``) and the py-spy
profile (``--part profile``)."""

from __future__ import annotations

from benchmarks.report_format import loads, logged

#: The scripts whose output the report quotes verbatim, in its order: (script, title, note).
VERBATIM = (
    ("bench_reduced.py", "## 6. Reduced models: membrane and thick-wall sweeps 0-200 kPa",
     "Best of 3 sweeps (10 kPa steps); ratio to the neo-Hookean tube's sweep in the same "
     "process. Targets: membrane < 0.5 s, thick wall < 3 s."),
    ("bench_kernel.py", "### The material kernel",
     "Best of the repeats, the NumPy reference kernel and the compiled one "
     "(`clce_fem/model/kernel.c`) on the same points in one process; ratios to the neo-Hookean "
     "`P = mu F`, `C = mu I (x) I` there, and C's speed-up over NumPy. Model 2's director "
     "minimisation (a Riemannian Newton search in NumPy) is not compiled, so its rows gain "
     "little."),
    ("bench_linesearch.py", "### Line searches along whole load paths",
     "The package's driver to 40 kPa (coarse mesh), each SNES line search in turn in one "
     "process; counts are exact, time ratios see the machine's load."),
)


def _verbatim(log: list, script: str, title: str, note: str) -> list[str]:
    """The latest logged run of ``script``: its command, wall time and output."""
    for entry in reversed(log):  # the latest run of the script
        if script in entry["command"]:
            return [title, "", f"`{entry['command']}` ({entry['wall_s']:.0f} s). {note}", "",
                    "```", entry["stdout"].strip(), "```", ""]
    return []


def section_scripts(log: list) -> list[str]:
    """Section 6 and its neighbours: the output of each script of :data:`VERBATIM` that ran."""
    return [line for args in VERBATIM for line in _verbatim(log, *args)]


def section_jit(r: dict, log: list) -> list[str]:
    """Section 7: form compilation with an empty cache against a warm one."""
    j = r["jit"]
    c, w, q = j["cold"], j["warm_median"], j["cold_over_warm"]
    L = ["## 7. Form compilation (JIT)", "",
         f"`{logged(log, '--part jit')}`  ",
         "A fresh process with `XDG_CACHE_HOME` pointing to a new, empty temporary directory "
         "(so FFCx/DOLFINx compile everything), then the same with that cache warm "
         f"(median of {len(j['runs']) - 1}); coarse mesh; {loads(r)}. "
         f"{j['compiled_modules']} modules compiled.", "",
         "| step | cold (s) | warm (s) | cold / warm |", "|---|---:|---:|---:|"]
    for k, name in (("import_s", "imports"), ("lce_forms_s", "FibreProblem (LCE forms)"),
                    ("lce_first_eval_s", "first residual + Jacobian (Expressions)"),
                    ("lce_total_s", "LCE total"),
                    ("neo_hookean_forms_s", "neo-Hookean baseline forms (UFL J^-2/3)"),
                    ("process_s", "whole process")):
        L.append(f"| {name} | {c[k]:.1f} | {w[k]:.1f} | {q.get(k, 0):.1f} |")
    return L + [""]


def section_profile(r: dict, log: list) -> list[str]:
    """Section 8: the py-spy profile's phases, hot spots and functions by own time."""
    p = r["profile"]
    L = ["## 8. Profile of Newton iterations (py-spy)", "",
         f"`{logged(log, '--part profile')}`  ",
         f"Command inside: `{p['command']}`. Only the samples inside the profiled iterations "
         f"count ({p['samples']} samples); {loads(r)}.", "",
         "Phases: " + ", ".join(f"{f} {pct:.1f} %" for f, pct in p.get("phases", [])) + ".",
         "",
         "| hot spot (named native region, else innermost package function) | share |",
         "|---|---:|"]
    L += [f"| {name} | {pct:.1f} % |" for name, pct in p["hot_spots"][:10]]
    L += ["", "| function (own time, native frames included) | share |", "|---|---:|"]
    L += [f"| `{name}` | {pct:.1f} % |" for name, pct in p["own"][:8]]
    return L + [""]
