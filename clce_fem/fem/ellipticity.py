"""Where the fibre's energy loses strong ellipticity, and where it is laminated.

At a converged state the isochoric rank-one curvature ``q`` (:mod:`clce_fem.model.ellipticity`)
is evaluated at every quadrature point of the fibre (the plug left out): from the solver's own
tangent ``C`` with the pointwise energy, from the local solver's diagnostic with the relaxed
one (whose tangent gives ``q`` of the relaxed energy as well). :func:`ellipticity_columns` gives
the columns of ``results.csv``; :func:`point_volumes` the reference volume of each point (the
kinematics' volume element included, ghosts 0), for the volume fractions. Units: ``q`` over the
shear modulus ``mu`` (-).

Examples
--------
>>> from clce_fem.fem.ellipticity import ellipticity_columns
>>> ellipticity_columns(problem)                                      # doctest: +SKIP
{'ellipticity_min': -0.1, 'nonelliptic_fraction': 0.67}
"""

from __future__ import annotations

from mpi4py import MPI

import numpy as np
import ufl
from dolfinx import fem

from clce_fem.fem.quadrature import read
from clce_fem.model.ellipticity import acoustic_minimum
from clce_fem.model.laminate import unrelaxed
from clce_fem.model.material import response


def point_volumes(problem) -> np.ndarray:
    """The reference volume of each quadrature point (mm^3; 0 at ghost cells' points).

    ``int v dx`` for the quadrature space's test functions, with the kinematics' volume
    element (``2 pi R`` axisymmetric): computed once per problem.

    Examples
    --------
    >>> from clce_fem.fem.ellipticity import point_volumes
    >>> float(point_volumes(problem).sum()) > 0                         # doctest: +SKIP
    True
    """
    cached = getattr(problem, "_point_volumes", None)
    if cached is not None:
        return cached
    v = ufl.TestFunction(problem.rule.space(()))
    vec = fem.assemble_vector(fem.form(problem.dx(v)))
    n_owned = vec.index_map.size_local
    out = np.zeros(problem.rule.num_points)
    out[:n_owned] = vec.array[:n_owned]
    problem._point_volumes = out
    return out


def curvature(problem) -> tuple[np.ndarray, np.ndarray | None]:
    """``q / mu`` per quadrature point at the last material update (with the tangent).

    Returns
    -------
    pointwise : ndarray, shape (num_points,)
        Of the pointwise energy (NaN in the plug).
    relaxed : ndarray or None
        Of the relaxed energy (its tangent), ``None`` with the pointwise energy.

    Examples
    --------
    >>> from clce_fem.fem.ellipticity import curvature
    >>> q, q_relaxed = curvature(problem)                               # doctest: +SKIP
    """
    F = problem.rule.evaluate(problem.F)
    cached = getattr(problem, "_curvature", None)  # the columns and the fields of one state
    if cached is not None and np.array_equal(cached[0], F):
        return cached[1]
    problem._curvature = (F, _curvature(problem, F))
    return problem._curvature[1]


def _curvature(problem, F: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    C = read(problem.C, (3, 3, 3, 3))
    mask = problem.in_fibre
    mat = problem.case.material
    own, _, _ = acoustic_minimum(F[mask], C[mask])
    pointwise = np.full(len(F), np.nan)
    if problem.laminate is None:
        pointwise[mask] = own / mat.mu
        return pointwise, None
    relaxed = np.full(len(F), np.nan)
    relaxed[mask] = own / mat.mu
    # the pointwise energy's own tangent at the same state and directors
    Fb = np.cbrt(1 / np.linalg.det(F[mask]))[:, None, None] * F[mask]
    n = read(problem.directors, (problem.case.programme.ns, 3))[mask]
    base = response(Fb, problem.n0[mask], unrelaxed(mat), n_prev=n, tangent=True)
    pointwise[mask] = acoustic_minimum(Fb, base.C)[0] / mat.mu
    return pointwise, relaxed


def ellipticity_columns(problem, update: bool = True) -> dict[str, float]:
    """The ellipticity columns of a converged state (collective).

    ``update`` False: the material's tangent is current (the stability check just made it).

    ``ellipticity_min`` (the smallest ``q / mu`` of the pointwise energy over the fibre) and
    ``nonelliptic_fraction`` (the fraction of the fibre's volume where it is negative); with
    the relaxed energy also ``ellipticity_min_relaxed`` and ``laminate_fraction`` (the
    fraction of the volume that is laminated).

    Examples
    --------
    >>> from clce_fem.fem.ellipticity import ellipticity_columns
    >>> problem.solve(10.0)[0], sorted(ellipticity_columns(problem))    # doctest: +SKIP
    (True, ['ellipticity_min', 'nonelliptic_fraction'])
    """
    if update:
        problem.update_material(tangent=True)
    comm = problem.comm
    vol = point_volumes(problem) * problem.in_fibre
    total = comm.allreduce(float(vol.sum()))
    pointwise, relaxed = curvature(problem)
    fib = problem.in_fibre

    def smallest(q):
        local = float(np.min(q[fib])) if np.any(fib) else np.inf
        return comm.allreduce(local, op=MPI.MIN)

    def fraction(mask):
        return comm.allreduce(float(vol[mask].sum())) / total

    row = {"ellipticity_min": smallest(pointwise),
           "nonelliptic_fraction": fraction(fib & (pointwise < 0))}
    if relaxed is not None:
        row["ellipticity_min_relaxed"] = smallest(relaxed)
        row["laminate_fraction"] = fraction(fib & problem.laminate.active)
    return row


def onset_message(row: dict) -> str | None:
    """The progress line of a state whose pointwise energy is not strongly elliptic, or None.

    Examples
    --------
    >>> from clce_fem.fem.ellipticity import onset_message
    >>> print(onset_message({"pressure_kPa": 30.0, "ellipticity_min": -0.1,
    ...                      "nonelliptic_fraction": 0.67}))  # doctest: +NORMALIZE_WHITESPACE
      loses strong ellipticity at 30 kPa: min q/mu -0.1 in 67% of the wall
      (microstructure; --relaxation laminate relaxes it)
    >>> onset_message({"pressure_kPa": 30.0, "ellipticity_min": 0.02}) is None
    True
    """
    fraction = row.get("nonelliptic_fraction")
    if not isinstance(fraction, float) or fraction <= 0:
        return None
    laminated = row.get("laminate_fraction")
    how = (f"laminated in {100 * laminated:.0f}% of the wall" if isinstance(laminated, float)
           else "microstructure; --relaxation laminate relaxes it")
    return (f"  loses strong ellipticity at {row['pressure_kPa']:g} kPa: min q/mu "
            f"{row['ellipticity_min']:.3g} in {100 * fraction:.0f}% of the wall ({how})")


def write_microstructure(problem, fields: dict) -> None:
    """The cell fields of the ellipticity and the laminates (DG0, owned cells).

    ``ellipticity``: the smallest ``q / mu`` of the pointwise energy over the cell's points
    (0 in the plug); with the relaxed energy ``laminate_fraction`` (the fraction of the cell's
    points that are laminated), ``laminate_volume_fraction`` (the mean ``lam`` over them),
    ``laminate_amplitude`` (the mean ``|a|``) and ``laminate_normal`` (their mean normal, the
    sign of each aligned with the first; axisymmetric: along ``e_r, e_theta, e_z``).

    Parameters
    ----------
    problem : MixedProblem
        At a state whose tangent is current.
    fields : dict of str to dolfinx.fem.Function
        The DG0 functions by name; those missing are skipped.

    Examples
    --------
    >>> from clce_fem.fem.ellipticity import write_microstructure
    >>> write_microstructure(problem, {"ellipticity": writer.ellipticity})  # doctest: +SKIP
    """
    nq = len(problem.rule.weights)
    pointwise, _ = curvature(problem)
    per_cell = np.nan_to_num(pointwise, nan=np.inf).reshape(-1, nq).min(axis=1)
    values = {"ellipticity": np.where(np.isfinite(per_cell), per_cell, 0.0)}
    lam = problem.laminate
    if lam is not None:
        active = lam.active.reshape(-1, nq)
        count = np.maximum(active.sum(axis=1), 1)
        values["laminate_fraction"] = active.mean(axis=1)
        values["laminate_volume_fraction"] = (lam.lam.reshape(-1, nq) * active).sum(1) / count
        values["laminate_amplitude"] = (np.linalg.norm(lam.a, axis=1).reshape(-1, nq)
                                        * active).sum(1) / count
        N = lam.N.reshape(-1, nq, 3) * active[:, :, None]
        N *= np.where(np.einsum("cqi,ci->cq", N, N[:, 0]) < 0, -1.0, 1.0)[:, :, None]
        mean = N.sum(axis=1)
        norm = np.linalg.norm(mean, axis=1)
        values["laminate_normal"] = mean / np.where(norm > 0, norm, 1.0)[:, None]
    for name, f in fields.items():
        if name not in values:
            continue
        dofs = f.function_space.dofmap.list[:, 0]
        ncell = len(dofs)
        v = values[name][:ncell]
        f.x.array.reshape(-1, f.function_space.dofmap.index_map_bs)[dofs] = (
            v if v.ndim == 2 else v[:, None])
        f.x.scatter_forward()
