"""The documentation: every relative link of README.md and docs/*.md points to an existing file
(or to a page written separately that the build stands in for while it is missing), and, where
MkDocs is installed (the [docs] extra, ``make docs``), the site builds with ``mkdocs build
--strict`` without a warning, the demos rendered as pages."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _hooks():
    """tools/docs_hooks.py, loaded by path (it imports MkDocs only inside its hooks)."""
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "tools" / "docs_hooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _sources() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


@pytest.mark.parametrize("source", _sources(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_relative_links_point_to_existing_files(source):
    hooks = _hooks()
    text = source.read_text(encoding="utf-8")
    broken = []
    for start, _end, target in hooks.relative_links(text):
        path = hooks.link_path(target)
        target_file = (source.parent / path).resolve()
        stand_in = {(ROOT / "docs" / name).resolve() for name in hooks.PLACEHOLDERS}
        if path and not target_file.exists() and target_file not in stand_in:
            line = text.count("\n", 0, start) + 1
            broken.append(f"{source.relative_to(ROOT)}:{line}: {target}")
    assert not broken, "links to missing files:\n" + "\n".join(broken)


def test_relative_links_finds_links_but_not_code():
    hooks = _hooks()
    text = ("See [the model](model.md#2-energy), ![a picture\nover two lines](fig.png) and\n"
            "[ref]: ../validation/REPORT.md\n`[not](code.md)` [web](https://example.org) "
            "[here](#anchor)\n```\n[also not](fenced.md)\n```\n")
    assert [t for _s, _e, t in hooks.relative_links(text)] == [
        "model.md#2-energy", "fig.png", "../validation/REPORT.md"]
    assert hooks.link_path("model.md#2-energy") == "model.md"


def test_literate_demo_page():
    hooks = _hooks()
    source = ("# # Title\n#\n# Some *text*.\n\nimport sys\n\n\ndef main():\n    x = 1\n\n"
              "    # ## Inside\n    #\n    # More text.\n    return x  # a comment\n")
    page = hooks.literate(source, "demos/x.py")
    assert page.startswith("# Title\n\n*This page is the script `demos/x.py`")
    assert "```python\nimport sys\n\n\ndef main():\n    x = 1\n```" in page
    assert "## Inside\n\nMore text." in page
    assert "```python\n    return x  # a comment\n```" in page


def test_docstring_roles_shown_as_code():
    hooks = _hooks()
    html = ("see :func:<code>inflate</code>, :class:<code>~clce_fem.run.Run</code>; default "
            "<code>:data:`~clce_fem.model.presets.ALPHA`</code>, <code>:mod:`clce_fem.run`</code>")
    assert hooks.strip_roles(html) == ("see <code>inflate</code>, <code>Run</code>; default "
                                       "<code>ALPHA</code>, <code>clce_fem.run</code>")


def test_mkdocs_build_strict(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    site = tmp_path / "site"
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file",
         str(ROOT / "mkdocs.yml"), "--site-dir", str(site)],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    log = done.stdout + done.stderr
    assert done.returncode == 0, log
    warnings = [line for line in log.splitlines() if "WARNING" in line]
    assert not warnings, "\n".join(warnings)
    for demo in sorted((ROOT / "demos").glob("*.py")):
        page = site / "demos" / demo.stem / "index.html"
        assert page.is_file(), f"no page for {demo.name}"
        assert "highlight" in page.read_text(encoding="utf-8")  # its code, highlighted
    for page in ("index.html", "tutorial/index.html", "outputs/index.html",
                 "api/index.html", "validation/REPORT/index.html",
                 "benchmarks/RESULTS/index.html"):
        assert (site / page).is_file(), page
