"""RESULTS.md's section on landing past a snap (``bench_landing.py``): the path followed in
volume against the damped flow, per case and per landing, timed in one process."""

from __future__ import annotations

import re


def _end(run: dict) -> str:
    if run["status"] == "completed":
        return f"completed at {run['last_kPa']:g} kPa"
    peak = re.search(r"peaks at ([0-9.]+) kPa", run.get("stop_reason", ""))
    if run["status"] == "ballooned" and peak:
        return f"ballooned above {float(peak.group(1)):g} kPa"
    return f"stopped at {run['last_kPa']:g} kPa"


def _landings(run: dict) -> str:
    """The landings of a run: pressure, the method that found it, Newton iterations, time."""
    parts = []
    for j in run["jumps"]:
        its = "-" if j["newton_its"] is None else str(j["newton_its"])
        wall = "-" if j["wall_s"] is None else f"{j['wall_s']:.1f} s"
        parts.append(f"{j['pressure_kPa']:g} kPa: {j['method']}, {its} its, {wall}")
    return "; ".join(parts) or "none"


def section_landing(r: dict) -> list[str]:
    """Per case: both runs (end, states, Newton iterations, time, landings) and the ratios."""
    L = ["## Landing past a snap: the path in volume against the damped flow", "",
         f"`{r['command']}`: per case the axisymmetric whole programme (meridian level "
         f"`{r['mesh']}`, Fourier stability m <= 4 at every state) twice in one process, "
         "`--snap path` (the default: the equilibrium path in volume to the landing state, the "
         "damped flow where it cannot be followed) and `--snap relax` (the damped flow at "
         "once). A landing's Newton iterations and time run from the branch's end to the "
         "state it lands in; `method` says what found it: `path` where the path came back up "
         "at the pressure maximum on a stable branch, `flow` where the path gave way to the "
         "flow (its volume turned back and forth, it crossed a bifurcation or it ballooned) "
         "or under `--snap relax`. A jump that one method records and the other does not is "
         "a passage the other made without a snap (the path through a sharp turn with the "
         "pressure rising, the flow by a 1% pressure step).", "",
         "| case | snap | end | states | Newton its | time | landings (pressure: method, "
         "Newton its, time) |", "|---|---|---|---|---|---|---|"]
    for name, case in r["cases"].items():
        for method in ("path", "relax"):
            run = case[method]
            L.append(f"| {name} | {method} | {_end(run)} | {run['states']} | "
                     f"{run['newton_its']} | {run['wall_s']:.1f} s | {_landings(run)} |")
    L += ["", "| case | time path / flow | Newton its path / flow |", "|---|---|---|"]
    for name, case in r["cases"].items():
        p, f = case["path"], case["relax"]
        L.append(f"| {name} | {p['wall_s'] / f['wall_s']:.2f} | "
                 f"{p['newton_its'] / max(f['newton_its'], 1):.2f} |")
    return L + [""]
