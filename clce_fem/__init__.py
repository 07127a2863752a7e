"""clce-fem: pneumatic actuation of programmed cholesteric LCE hollow fibres.

Units throughout: lengths mm, moduli and pressures kPa, forces mN, angles rad (``*_deg`` in
degrees), wavelengths nm.

The NumPy kernels (:mod:`clce_fem.material`, :mod:`clce_fem.director`) and the semi-analytic
models (:mod:`clce_fem.membrane`, :mod:`clce_fem.thickwall`) need only NumPy/SciPy; the 3D solver
needs DOLFINx 0.11, petsc4py, mpi4py and gmsh.
"""

try:  # the DOLFINx wheel needs mpi4py.MPI imported before dolfinx/petsc4py
    from mpi4py import MPI as _MPI  # noqa: F401
except ImportError:  # pragma: no cover - NumPy-only installs
    pass

from . import presets
from .director import helix_angles, programmed_directors
from .material import Response, isochoric_response, response
from .params import Case, Geometry, Loading, Material, ParameterError, Programme, make_case

__version__ = "0.1.0"


def inflate(case: Case, kinematics: str = "3d", mesh: str | None = None, output=None,
            **options):
    """Inflate ``case`` with the finite elements of ``kinematics`` ("axisymmetric" or "3d",
    seeded by an axisymmetric run unless ``seed="none"``) on mesh level ``mesh``, writing the
    run folder ``output`` (mm, kPa); returns the :class:`clce_fem.loading.RunResult`. Needs
    DOLFINx. See :func:`clce_fem.runner.inflate` for ``options``.

    Examples
    --------
    >>> import clce_fem                                                  # doctest: +SKIP
    >>> case = clce_fem.make_case("twisted", pmax=60)                    # doctest: +SKIP
    >>> run = clce_fem.inflate(case, "axisymmetric", output="runs/tw")   # doctest: +SKIP
    >>> run.status, run.rows[-1]["twist_deg"]                            # doctest: +SKIP
    """
    from .runner import inflate as _inflate

    return _inflate(case, kinematics, mesh, output, **options)

__all__ = [
    "Case",
    "Geometry",
    "Loading",
    "Material",
    "ParameterError",
    "Programme",
    "Response",
    "helix_angles",
    "inflate",
    "isochoric_response",
    "make_case",
    "presets",
    "programmed_directors",
    "response",
]
