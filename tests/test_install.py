"""The package installed as a user installs it (a wheel, not editable), used from outside the
checkout: the ``clce-fem`` command and the README's Python example run with no source tree."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("dolfinx")
pytestmark = pytest.mark.dolfinx

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> dict:
    """The package built into a wheel and installed into a fresh folder (``pip --target``,
    no dependencies: this environment's DOLFINx serves), and the environment that uses it."""
    pytest.importorskip("setuptools")  # the build backend, used without build isolation
    base = tmp_path_factory.mktemp("install")
    wheels, target = base / "wheels", base / "site"
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "wheel", "--no-deps", "--no-build-isolation", "-w", str(wheels),
                    str(ROOT)], check=True, capture_output=True, timeout=300)
    wheel = next(wheels.glob("clce_fem-*.whl"))
    subprocess.run([*pip, "install", "--no-deps", "--target", str(target), str(wheel)],
                   check=True, capture_output=True, timeout=300)
    env = {**os.environ, "PYTHONPATH": str(target)}
    env.pop("CLCE_VALIDATION_FIGURES", None)
    work = base / "work"  # outside the checkout: nothing of the source tree is importable
    work.mkdir()
    return {"env": env, "cwd": work, "bin": target / "bin"}


def _run(installed: dict, argv: list[str], timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(argv, cwd=installed["cwd"], env=installed["env"], capture_output=True,
                          text=True, timeout=timeout)


def test_the_installed_package_is_not_the_checkout(installed):
    proc = _run(installed, [sys.executable, "-c", "import clce_fem, clce_fem.model.ckernel as k;"
                            "print(clce_fem.__file__); print(k.SOURCE.exists())"])
    path, kernel_source = proc.stdout.split()
    assert not Path(path).is_relative_to(ROOT), path
    assert kernel_source == "True"  # kernel.c ships with the wheel


def test_installed_command_runs_outside_the_checkout(installed):
    cmd = installed["bin"] / "clce-fem"
    proc = _run(installed, [str(cmd), "inflate", "--alignment", "twisted", "--pmax", "10",
                            "--kinematics", "axisymmetric", "--mesh", "coarse", "--quiet",
                            "--no-stability", "--output", "tw"])
    assert proc.returncode == 0, proc.stderr[-2000:]
    run_dir = installed["cwd"] / "tw"
    assert (run_dir / "results.csv").exists() and (run_dir / "run.toml").exists()


def test_readme_python_example_runs_as_printed(installed):
    text = (ROOT / "README.md").read_text()
    code = re.search(r"## From Python\s+```python\n(.*?)```", text, re.S).group(1)
    proc = _run(installed, [sys.executable, "-c", code])
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Run(twisted, axisymmetric: completed" in proc.stdout
    assert (installed["cwd"] / "runs" / "tw-axi" / "curves.png").exists()
