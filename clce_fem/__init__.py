"""clce-fem: pneumatic actuation of programmed cholesteric LCE hollow fibres.

A case (:func:`make_case`: the paper's samples, or any geometry, material and director
programme) is inflated with one of four model kinds by :func:`inflate`, which returns a
:class:`Run`; :meth:`Run.open` reads a run folder back.

Units throughout: lengths mm, moduli and pressures kPa, forces mN, angles rad (``*_deg`` in
degrees), wavelengths nm.

Examples
--------
>>> import clce_fem
>>> case = clce_fem.make_case("twisted", pmax=40)
>>> run = clce_fem.inflate(case, kinematics="thickwall")
>>> f"{run['length_strain'][-1]:+.3f}"
'-0.076'

The layers, each importing only those before it: :mod:`clce_fem.model` (parameters, the
paper's data, the energy; NumPy), :mod:`clce_fem.reduced` (membrane and thick-wall models),
:mod:`clce_fem.fem` (meshes and finite-element problems; DOLFINx), :mod:`clce_fem.output`,
:mod:`clce_fem.solvers` (stepping, arc length, flow, seed), :mod:`clce_fem.pictures`,
:mod:`clce_fem.programming`, :mod:`clce_fem.run` (this API) and :mod:`clce_fem.cli`.
"""

try:  # the DOLFINx wheel needs mpi4py.MPI imported before dolfinx/petsc4py
    from mpi4py import MPI as _MPI  # noqa: F401
except ImportError:  # pragma: no cover - NumPy-only installs
    pass

from clce_fem.model import presets
from clce_fem.model.director import helix_angles, programmed_directors
from clce_fem.model.kinds import KINDS
from clce_fem.model.material import Response, isochoric_response, response
from clce_fem.model.params import (
    Case,
    Geometry,
    Loading,
    Material,
    ParameterError,
    Programme,
    make_case,
)
from clce_fem.run import Run, inflate

__version__ = "0.1.0"

__all__ = [
    "KINDS",
    "Case",
    "Geometry",
    "Loading",
    "Material",
    "ParameterError",
    "Programme",
    "Response",
    "Run",
    "helix_angles",
    "inflate",
    "isochoric_response",
    "make_case",
    "presets",
    "programmed_directors",
    "response",
]
