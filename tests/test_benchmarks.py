"""The benchmark report: RESULTS.md and its figures rendered from the committed raw results
(``benchmarks/data``) equal the committed ones, so a stale RESULTS.md or a broken renderer
fails; and the runner's command line loads. Fast: no solve, no PETSc, only the report."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"


def _run_all():
    """``benchmarks.run_all``, the report's renderer."""
    from benchmarks import run_all

    return run_all


@pytest.fixture(scope="module")
def rendered(tmp_path_factory) -> Path:
    """RESULTS.md and figures/ rendered from benchmarks/data into a temporary directory."""
    run_all = _run_all()
    out = tmp_path_factory.mktemp("bench-report")
    results, log, runs = run_all.load_dir(run_all.DATA)
    run_all.write_report(results, log, runs, out / "RESULTS.md", out / "figures")
    return out


def test_results_md_is_rendered_from_the_committed_data(rendered):
    """The committed RESULTS.md is exactly what benchmarks/data renders to (its header's dates
    come from data/log.json, so no line is excepted): rerender with
    ``python -m benchmarks.run_all --report-only benchmarks/data`` after changing either."""
    new = (rendered / "RESULTS.md").read_text().splitlines()
    old = (BENCH / "RESULTS.md").read_text().splitlines()
    diff = [(i + 1, a, b) for i, (a, b) in enumerate(zip(old, new, strict=False)) if a != b]
    assert not diff and len(old) == len(new), (
        f"{len(old)} committed against {len(new)} rendered lines; first differences "
        f"(line, committed, rendered): {diff[:3]}")


def test_figures_are_rendered_and_linked(rendered):
    """Every figure RESULTS.md links is drawn, with the committed figure's pixel size."""
    import matplotlib.image as mpimg

    text = (rendered / "RESULTS.md").read_text()
    names = sorted(p.name for p in (rendered / "figures").glob("*.png"))
    assert names == sorted(p.name for p in (BENCH / "figures").glob("*.png"))
    for name in names:
        assert f"](figures/{name})" in text
        new, old = mpimg.imread(rendered / "figures" / name), mpimg.imread(BENCH / "figures" / name)
        assert new.shape == old.shape


def test_run_all_help():
    """``python -m benchmarks.run_all --help`` exits 0 and lists --report-only."""
    proc = subprocess.run([sys.executable, "-m", "benchmarks.run_all", "--help"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "--report-only" in proc.stdout
