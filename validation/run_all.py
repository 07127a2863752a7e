"""Regenerate the validation material: the reduced-model comparison page and its figures,
then the slow 3D validations of the test suite (``pytest -m slow``).

    python validation/run_all.py
"""

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main() -> int:
    steps = [[sys.executable, str(HERE / "reduced_models.py")],
             [sys.executable, "-m", "pytest", "-q", "-m", "slow", str(HERE.parent / "tests")]]
    for cmd in steps:
        print("$", " ".join(cmd), flush=True)
        rc = subprocess.call(cmd, cwd=HERE.parent)
        if rc != 0:
            return rc
    return 0


if __name__ == "__main__":
    sys.exit(main())
