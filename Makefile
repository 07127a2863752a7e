# clce-fem developer commands. `make test` is the test command; `make demo` runs the main demo.
# Both create .venv on first use (tools/venv.sh finds a Python >= 3.12; override with PYTHON=).

VENV   ?= .venv
PY     := $(VENV)/bin/python
VENVSH := tools/venv.sh

.PHONY: help venv demo test test-fast validate bench lint docs clean distclean

help:
	@echo "make demo      twisted fibre: thick wall, axisymmetric, 3D seeded to 50 kPa, renders"
	@echo "make test      run the test suite with pytest (creates .venv on first use)"
	@echo "make test-fast the NumPy-only tests (no DOLFINx, no MPI; under a minute)"
	@echo "make validate  run validation/run_all.py"
	@echo "make bench     run benchmarks/run_all.py"
	@echo "make lint      ruff check (installs the [dev] extra)"
	@echo "make docs      build the documentation into site/ (mkdocs --strict; the [docs] extra)"
	@echo "make clean     remove caches and build outputs (keeps .venv)"
	@echo "make distclean clean, and also remove .venv"

venv:
	@VENV=$(VENV) bash $(VENVSH)

# The twisted fibre: the thick-wall model (seconds); its whole programme axisymmetric (a minute or
# two: the snap, the cascade of small snaps after it, ballooning), rendered; then the 3D
# solver on the coarse mesh seeded by the axisymmetric run, to 50 kPa (the 3D run through the
# snap takes ~15 min: benchmarks/RESULTS.md), rendered.
demo: venv
	$(PY) demos/inflate.py --alignment twisted --kinematics thickwall --output runs/twisted-thickwall
	$(PY) demos/inflate.py --alignment twisted --kinematics axisymmetric --mesh default --output runs/twisted-axisymmetric --render
	$(PY) demos/inflate.py --alignment twisted --mesh coarse --pmax 50 --seed-mesh default --output runs/twisted-3d --render

test: venv
	$(PY) -m pytest -q

# The NumPy-only tier (no DOLFINx, no MPI; under a minute): the models, the command line, the
# reports, the layering and the docstrings.
test-fast: venv
	$(PY) -m pytest -q -m "not dolfinx and not mpi and not slow"

validate: venv
	$(PY) -m validation.run_all

bench: venv
	$(PY) -m benchmarks.run_all

lint:
	@VENV=$(VENV) EXTRAS=wheel,render,test,docs,dev bash $(VENVSH)
	$(VENV)/bin/ruff check .

# The documentation (mkdocs.yml, docs/, demos/*.py rendered by tools/docs_hooks.py) into site/;
# --strict: any warning (a broken link or anchor, a docstring that does not parse) fails it.
docs:
	@VENV=$(VENV) bash $(VENVSH)
	$(VENV)/bin/mkdocs build --strict -d site

clean:
	rm -rf build dist *.egg-info .pytest_cache .ruff_cache runs site
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV)
