"""Run every benchmark (each prints ratios against a baseline timed in the same process).

    python benchmarks/run_all.py
"""

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main() -> int:
    rc = 0
    for script in ("bench_kernel.py", "bench_reduced.py"):
        print(f"$ python benchmarks/{script}", flush=True)
        rc |= subprocess.call([sys.executable, str(HERE / script)], cwd=HERE.parent)
    return rc


if __name__ == "__main__":
    sys.exit(main())
