"""The linear solvers that ``bench_scaling.py --part sizes`` times on one assembled Newton
system: MUMPS LU and LDL^T, GMRES with a lagged LU, and the Schur-complement fieldsplit with
GAMG or an exact displacement-block solve (:func:`timed_ksp`), and the index sets,
near-nullspace and pressure mass matrix the fieldsplit needs (:func:`fieldsplit_setup`)."""

from __future__ import annotations

import itertools
import time

from mpi4py import MPI

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from clce_fem.fem import fibremesh as geo
from clce_fem.fem.fibre import FibreProblem


def fieldsplit_setup(pb: FibreProblem) -> tuple:
    """Index sets of the displacement and multiplier dofs of ``pb.W`` (owned, global), the
    rigid-body near-nullspace composed on the displacement set (PCFIELDSPLIT hands it to the
    sub-matrix), the form ``-1/mu p q dx`` (Schur-complement preconditioner block) and the
    near-nullspace vectors (kept referenced with the index sets)."""
    W, msh = pb.W, pb.fibre.mesh
    imap = W.dofmap.index_map
    n_own, r0 = imap.size_local * W.dofmap.index_map_bs, imap.local_range[0]
    V, umap = W.sub(0).collapse()
    Q, pmap = W.sub(1).collapse()
    umap, pmap = np.asarray(umap).ravel(), np.asarray(pmap).ravel()
    nV = V.dofmap.index_map.size_local
    uloc, ploc = umap[: 3 * nV], pmap[: Q.dofmap.index_map.size_local]
    assert np.all(uloc < n_own) and np.all(ploc < n_own)
    is_u = PETSc.IS().createGeneral((uloc + r0).astype(PETSc.IntType), comm=pb.comm)
    is_u.setBlockSize(3)
    is_p = PETSc.IS().createGeneral((ploc + r0).astype(PETSc.IntType), comm=pb.comm)
    xyz = V.tabulate_dof_coordinates()[:nV]
    vecs = []
    for k in range(6):
        m = np.zeros((nV, 3))
        if k < 3:
            m[:, k] = 1.0
        else:
            i, j = (k - 2) % 3, (k - 1) % 3
            m[:, i], m[:, j] = -xyz[:, j], xyz[:, i]
        v = PETSc.Vec().createMPI((3 * nV, PETSc.DECIDE), bsize=3, comm=pb.comm)
        v.array[:] = m.ravel()
        for w in vecs:
            v.axpy(-v.dot(w), w)
        v.normalize()
        vecs.append(v)
    is_u.compose("nearnullspace", PETSc.NullSpace().create(vectors=vecs, comm=pb.comm))
    Q0 = fem.functionspace(msh, ("DG", 0))
    inv_mu = fem.Function(Q0)
    inv_mu.x.array[:] = 1 / pb.case.material.mu
    cap = pb.fibre.cell_tags.find(geo.CAP)
    inv_mu.x.array[Q0.dofmap.list[cap].ravel()] = 1 / (pb.opts.cap_ratio * pb.case.material.mu)
    _, dp = ufl.split(ufl.TrialFunction(W))
    _, q = ufl.split(ufl.TestFunction(W))
    mass = fem.form(-inv_mu * dp * q * ufl.dx(domain=msh, metadata={"quadrature_degree": 2}))
    return is_u, is_p, mass, vecs


#: The PETSc options of ``fieldsplit_gamg`` (``fieldsplit_exact_u`` swaps the GAMG ones for
#: MUMPS LU), set under each solver's own prefix.
FIELDSPLIT = {"ksp_type": "fgmres", "ksp_rtol": 1e-8, "ksp_max_it": 300,
              "ksp_gmres_restart": 300, "pc_fieldsplit_type": "schur",
              "pc_fieldsplit_schur_fact_type": "full",
              "pc_fieldsplit_schur_precondition": "a11",
              "fieldsplit_u_ksp_type": "preonly", "fieldsplit_u_pc_type": "gamg",
              "fieldsplit_u_pc_gamg_threshold": 0.02, "fieldsplit_u_mg_levels_pc_type": "sor",
              "fieldsplit_u_mg_levels_ksp_max_it": 3, "fieldsplit_p_ksp_type": "preonly",
              "fieldsplit_p_pc_type": "jacobi"}


_SERIAL = itertools.count()  # a fresh options prefix per KSP


def timed_ksp(comm, A: PETSc.Mat, P: PETSc.Mat, b: PETSc.Vec, kind: str,
              fs: tuple | None = None) -> tuple[dict, PETSc.Vec]:
    """Set up and solve ``A x = b`` with the solver ``kind``; times (s) and iterations."""
    ksp = PETSc.KSP().create(comm)
    prefix = f"bs{next(_SERIAL)}_"
    ksp.setOptionsPrefix(prefix)
    ksp.setOperators(A, P)
    pc = ksp.getPC()
    if kind in ("mumps_lu", "mumps_ldlt"):
        ksp.setType("preonly")
        pc.setType("lu" if kind == "mumps_lu" else "cholesky")
        pc.setFactorSolverType("mumps")
    elif kind == "gmres_lagged_lu":
        ksp.setType("gmres")
        ksp.setGMRESRestart(100)
        ksp.setTolerances(rtol=1e-10, atol=1e-14, max_it=100)
        pc.setType("lu")
        pc.setFactorSolverType("mumps")
    elif kind.startswith("fieldsplit"):
        is_u, is_p, _, _ = fs
        opts = PETSc.Options()
        settings = dict(FIELDSPLIT)
        if kind == "fieldsplit_exact_u":
            settings = {k: v for k, v in settings.items() if "_pc_gamg" not in k
                        and "_mg_levels" not in k}
            settings.update({"fieldsplit_u_pc_type": "lu",
                             "fieldsplit_u_pc_factor_mat_solver_type": "mumps"})
        for k, v in settings.items():
            opts[prefix + k] = v
        pc.setType("fieldsplit")
        pc.setFieldSplitIS(("u", is_u), ("p", is_p))
        ksp.setFromOptions()
    x = b.duplicate()
    comm.barrier()
    t0 = time.perf_counter()
    ksp.setUp()
    t1 = time.perf_counter()
    ksp.solve(b, x)
    t2 = time.perf_counter()
    info = {"setup": t1 - t0, "solve": t2 - t1, "total": t2 - t0,
            "its": ksp.getIterationNumber(), "reason": int(ksp.getConvergedReason())}
    if kind.startswith("mumps"):
        Fm = pc.getFactorMatrix()
        info["mumps_mem_mb_total"] = int(Fm.getMumpsInfog(22))  # INFOG(22): MB, all ranks
    for k in ("setup", "solve", "total"):
        info[k] = comm.allreduce(info[k], op=MPI.MAX)
    ksp.destroy()
    return info, x


#: The linear solvers timed on every mesh (``--kinds``); the fieldsplit ones are added on small
#: meshes.
ALL_KINDS = ("mumps_lu", "mumps_ldlt", "gmres_lagged_lu")
