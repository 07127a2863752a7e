"""The benchmarks: speed of the kernels, solvers and runs, as ratios measured in one process
(``python -m benchmarks.run_all``)."""
