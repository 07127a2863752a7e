"""The docstrings' examples run and pass, and every public name of the package has an
``Examples`` section.

The NumPy-only modules (:data:`DOCTESTED`) import no DOLFINx; the finite-element, driver,
programming, picture and command-line modules (:data:`FEM_DOCTESTED`) run their examples with
DOLFINx imported, the lines that need a mesh and a solve marked ``+SKIP``. The check that every
public name has an Examples section reads the sources (AST, no import), all of ``clce_fem``
but :data:`NOT_YET_DOCUMENTED` (none now)."""

import ast
import doctest
import importlib
import inspect
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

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


# --- every public name of the package, read from the sources --------------------------------

PACKAGE = Path(__file__).resolve().parents[1] / "clce_fem"
#: Modules (paths under clce_fem/) whose docstrings are still being written: left out of the
#: AST check until they pass it.
NOT_YET_DOCUMENTED: frozenset[str] = frozenset()
#: A numpydoc Examples section: the header line and its underline.
EXAMPLES = re.compile(r"^[ \t]*Examples[ \t]*\n[ \t]*-{3,}[ \t]*$", re.MULTILINE)


def _public_defs(body: list[ast.stmt], prefix: str = "") -> list[tuple[str, ast.AST]]:
    """The public functions and classes of a module or class ``body`` (also under ``if`` and
    ``try``), the methods and properties of its classes; not ``_private`` names, ``__init__``,
    property setters or functions nested in functions."""
    out: list[tuple[str, ast.AST]] = []
    for node in body:
        if isinstance(node, ast.If | ast.Try):
            blocks = [node.body, node.orelse, *(getattr(node, "handlers", None) or []),
                      getattr(node, "finalbody", [])]
            for block in blocks:
                out += _public_defs(block.body if isinstance(block, ast.excepthandler)
                                    else block, prefix)
            continue
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            continue
        if node.name.startswith("_"):
            continue
        if any(isinstance(d, ast.Attribute) and d.attr in ("setter", "deleter")
               for d in getattr(node, "decorator_list", [])):
            continue  # the property's getter carries its docstring
        out.append((prefix + node.name, node))
        if isinstance(node, ast.ClassDef):
            out += _public_defs(node.body, f"{prefix}{node.name}.")
    return out


def _missing_examples(source: str) -> list[str]:
    """The public names defined in ``source`` whose docstring has no Examples section."""
    return [name for name, node in _public_defs(ast.parse(source).body)
            if not EXAMPLES.search(ast.get_docstring(node) or "")]


def _sources() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py")
                  if p.relative_to(PACKAGE).as_posix() not in NOT_YET_DOCUMENTED)


def test_every_public_name_has_an_examples_section():
    """Every public function, class, method and property of the package (but
    :data:`NOT_YET_DOCUMENTED`) has a numpydoc Examples section, read by AST (no import)."""
    missing = [f"{path.relative_to(PACKAGE.parent).as_posix()}: {name}"
               for path in _sources() for name in _missing_examples(path.read_text())]
    assert not missing, (f"{len(missing)} public names without an Examples section:\n  "
                         + "\n  ".join(missing))


def test_the_ast_check_sees_what_it_should():
    """Classes, methods, properties and functions under ``if`` are checked; private names,
    ``__init__``, setters and nested functions are not; a mere mention of "Examples" is no
    section."""
    source = '''
class A:
    """No section. Examples: none."""

    def __init__(self): pass

    @property
    def size(self):
        """Examples
        --------
        >>> 1
        1
        """

    @size.setter
    def size(self, value): pass

    def method(self): pass

    def _private(self): pass


def outer():
    """Examples
    --------
    >>> outer()
    """
    def inner(): pass


if True:
    def conditional(): pass
'''
    assert _missing_examples(source) == ["A", "A.method", "conditional"]


def test_the_ast_check_reads_the_whole_package():
    """The sources include every subpackage (a broken listing would check nothing), and every
    module left out still exists (remove it from :data:`NOT_YET_DOCUMENTED` once it passes)."""
    names = {p.relative_to(PACKAGE).as_posix() for p in _sources()}
    for name in ("run.py", "fem/problem.py", "solvers/inflation.py", "model/params.py",
                 "reduced/paths.py", "output/tables.py", "pictures/render.py", "cli/main.py",
                 "programming/simulate.py"):
        assert name in names
    assert all((PACKAGE / name).is_file() for name in NOT_YET_DOCUMENTED)


# --- the examples of the modules that need DOLFINx ------------------------------------------

#: The modules whose examples run with DOLFINx (and gmsh, pyvista) importable: the solve lines
#: are ``+SKIP``, the rest (options, helpers, small meshes, the reduced runs) run.
FEM_DOCTESTED: tuple[str, ...] = (
    *_package("clce_fem.fem"), *_package("clce_fem.solvers"), *_package("clce_fem.programming"),
    *_package("clce_fem.cli"), "clce_fem.pictures.frames", "clce_fem.pictures.render",
    "clce_fem.pictures.revolve")


@pytest.mark.dolfinx
@pytest.mark.parametrize("name", FEM_DOCTESTED)
def test_fem_examples_pass(name):
    """Every example of the module that does not need a solve prints what is written under
    it."""
    module = importlib.import_module(name)
    failed, attempted = doctest.testmod(module, optionflags=FLAGS, report=True)
    assert failed == 0, f"{name}: {failed} of {attempted} examples failed (the output above)"
