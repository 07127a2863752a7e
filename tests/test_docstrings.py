"""The docstrings' examples run and pass, and every public name of the documented modules has
an ``Examples`` section. NumPy only: none of these modules imports DOLFINx."""

import doctest
import importlib
import inspect
import pkgutil
import subprocess
import sys

import pytest


def _package(name: str) -> list[str]:
    """``name`` and every module of that package."""
    path = importlib.import_module(name).__path__
    return [name] + [f"{name}.{m.name}" for m in pkgutil.iter_modules(path)]


#: The modules that are ours to document: every public name has an Examples section.
DOCUMENTED: tuple[str, ...] = (*_package("clce_fem.model"), *_package("clce_fem.reduced"),
                               *_package("clce_fem.output"), "clce_fem.pictures.colour",
                               "clce_fem.pictures.curves", "clce_fem.pictures.curve_set",
                               "clce_fem.pictures.panels")
#: The modules whose examples run (the API's two have examples but are documented elsewhere).
DOCTESTED: tuple[str, ...] = ("clce_fem", "clce_fem.run", *DOCUMENTED)
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _public(module) -> list[tuple[str, object]]:
    """The public functions and classes defined in ``module``, and their public methods."""
    out = []
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
            continue
        if not (inspect.isfunction(obj) or inspect.isclass(obj)):
            continue
        out.append((name, obj))
        if inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if isinstance(member, (staticmethod, classmethod)):
                    member = member.__func__
                elif isinstance(member, property):
                    member = member.fget
                if not attr.startswith("_") and inspect.isfunction(member):
                    out.append((f"{name}.{attr}", member))
    return out


@pytest.mark.parametrize("name", DOCTESTED)
def test_examples_pass(name):
    """Every example in the module's docstrings prints what is written under it."""
    module = importlib.import_module(name)
    failed, attempted = doctest.testmod(module, optionflags=FLAGS, report=True)
    assert attempted > 0, f"{name}: no examples"
    assert failed == 0, f"{name}: {failed} of {attempted} examples failed (the output above)"


@pytest.mark.parametrize("name", DOCUMENTED)
def test_public_names_have_examples(name):
    """Every public function, class and method defined in the module shows an example."""
    module = importlib.import_module(name)
    missing = [n for n, obj in _public(module) if "Examples" not in (inspect.getdoc(obj) or "")]
    assert not missing, f"{name}: no Examples section in the docstrings of {', '.join(missing)}"


def test_documented_modules_do_not_import_dolfinx():
    """Importing every documented module (in a fresh interpreter) leaves DOLFINx unimported."""
    code = (f"import importlib, sys\nfor m in {DOCTESTED!r}:\n    importlib.import_module(m)\n"
            "sys.exit('dolfinx' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr or "dolfinx was imported"


def test_modules_are_found():
    """The package listing finds the modules (a broken listing would test nothing)."""
    for name in ("clce_fem.model.material", "clce_fem.reduced.paths",
                 "clce_fem.reduced.continuation", "clce_fem.output.tables"):
        assert name in DOCUMENTED
