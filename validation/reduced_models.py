"""Regenerate the figures and the numbers of ``validation/reduced_models.md``.

Runs the membrane and thick-wall models (model 1 with equilibrium paths; model 2 with the
pressure-controlled sweeps only, its kernel is ~20x slower) for the paper's four samples and the
9 deg/mm twisted fibre, writes ``validation/figures/<sample>_<kinematics>_m<model>.png`` and
``validation/data/summaries.json``, and prints one line per run.

    PYTHONPATH=. python -m validation.reduced_models [--model 1|2|both]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from clce_fem.pictures.curves import observation_points, plot_curves
from clce_fem.reduced.study import run
from validation.vlib import pointwise_case

FIG = Path(__file__).resolve().parent / "figures"
SAMPLES = {"polydomain": {}, "longitudinal": {}, "circumferential": {},
           "twisted18": {}, "twisted9": {}}  # the paper's samples (clce_fem.model.presets)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", default="both", choices=("1", "2", "both"))
    args = ap.parse_args()
    models = (1, 2) if args.model == "both" else (int(args.model),)
    FIG.mkdir(parents=True, exist_ok=True)
    out_json = FIG.parent / "data" / "summaries.json"
    results = json.loads(out_json.read_text()) if out_json.exists() else {}
    for model in models:
        for name, kw in SAMPLES.items():
            kw = dict(kw)
            alignment = kw.pop("alignment", name)
            case = pointwise_case(alignment, model=model, **kw)
            for kin in ("membrane", "thickwall"):
                study = run(case, kin, paths=(model == 1))
                key = f"{name}_{kin}_m{model}"
                results[key] = {"summary": study.summary, "timings": study.timings}
                pr = case.programme
                plot_curves(FIG / f"{key}.png",
                            {"inflation": study.inflation, "deflation": study.deflation},
                            study.branches,
                            observation_points(alignment, pr.hand, pr.twist_density),
                            title=f"{name} ({pr.hand}), {kin}, model {model}",
                            pmax=case.loading.pmax)
                s = study.summary
                print(key, json.dumps({k: s[k] for k in ("jumps_up", "ballooning_kPa",
                                                         "max_contraction")}, default=str))
                tmp = out_json.with_suffix(".tmp")
                tmp.write_text(json.dumps(results, indent=1, default=str))
                tmp.replace(out_json)


if __name__ == "__main__":
    main()
