"""Gent's effective compression modulus of each block of a pad, from the block's own Poisson problem.

A thin incompressible rubber layer of thickness ``h0``, bonded to a rigid plate and with its
lower face free of shear (lubricated by the film), squeezed by ``eps``: the lateral flow of
rubber gives ``-Lap p = 3 G eps / h0^2 = E eps / h0^2`` on the block, ``p = 0`` on its free
edges, so the mean stress is ``<sigma> = E eps (1 + <psi> / h0^2)`` with ``-Lap psi = 1``,
``psi = 0`` on the free edges (docs/model.md). Hence, per block,

    E_eff = E (1 + <psi>_block / h0^2)

(``R^2/8`` for a disc: the seed's ``[1 + (R/h0)^2/8] E``; ``w^2/12`` for a strip of width
``w``). Free edges are the block's edges at the rim, at drained channels and at resolved
channels; ``closed`` and ``symmetry`` sides are mirror lines (natural condition). A block is a
connected component of the ``blocks`` cells. Channel cells get ``E`` (no confinement).
This module does not solve the film; ``compliant`` uses the DG0 field it returns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from treadsim.fem import MPI, PETSc, dolfinx  # noqa: F401 - import order (treadsim.fem)

import ufl  # noqa: E402


@dataclass
class BlockModulus:
    """The effective modulus of one block.

    Attributes:
        area: block area, m^2.  mean_psi: <psi> over the block, m^2.
        effective_modulus: E (1 + <psi>/h0^2), Pa.
    """

    area: float
    mean_psi: float
    effective_modulus: float


def block_components(pad) -> tuple[np.ndarray, int]:
    """Connected components (cells sharing a vertex) of the ``blocks`` cells.

    Returns:
        (component per local cell, -1 for non-block cells; number of components). Same
        numbering on every rank (computed on rank 0 from the gathered block cells).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    mesh = pad.mesh
    comm = mesh.comm
    tdim = mesh.topology.dim
    mesh.topology.create_connectivity(tdim, 0)
    c2v = mesh.topology.connectivity(tdim, 0)
    cmap, vmap = mesh.topology.index_map(tdim), mesh.topology.index_map(0)
    n_owned = cmap.size_local
    n_local = n_owned + cmap.num_ghosts
    tags = pad.cell_tags
    is_block = np.zeros(n_local, dtype=bool)
    is_block[tags.indices[tags.values == pad.groups["blocks"]]] = True
    is_block[n_owned:] = False  # ghosts take their owner's label below (tags may skip them)
    cells = np.flatnonzero(is_block).astype(np.int32)
    verts = np.array([vmap.local_to_global(c2v.links(c)) for c in cells],
                     dtype=np.int64).reshape(len(cells), -1)
    gcells = cmap.local_to_global(cells).astype(np.int64)
    gathered = comm.gather((gcells, verts), root=0)
    label_of = None
    if comm.rank == 0:
        gc = np.concatenate([g for g, _ in gathered])
        gv = np.concatenate([v for _, v in gathered if len(v)]) if len(gc) else np.zeros((0, 3))
        gc, first = np.unique(gc, return_index=True)
        gv = gv[first].astype(np.int64)
        _, vidx = np.unique(gv.ravel(), return_inverse=True)
        rows = np.repeat(np.arange(len(gc)), gv.shape[1])
        inc = coo_matrix((np.ones(len(rows)), (rows, vidx.ravel())),
                         shape=(len(gc), int(vidx.max()) + 1 if len(gc) else 0)).tocsr()
        n, labels = connected_components(inc @ inc.T, directed=False)
        label_of = (gc, labels, n)
    gc, labels, n = comm.bcast(label_of, root=0)
    Q = dolfinx.fem.functionspace(mesh, ("DG", 0))
    label = dolfinx.fem.Function(Q)
    label.x.array[:] = -1.0
    if len(cells):
        label.x.array[Q.dofmap.list[cells].ravel()] = labels[np.searchsorted(gc, gcells)]
    label.x.scatter_forward()
    comp = np.rint(label.x.array[Q.dofmap.list[np.arange(n_local)].ravel()]).astype(np.int64)
    return comp, int(n)


def effective_modulus(pad, youngs_modulus: float, thickness: float, degree: int = 2):
    """E_eff per block (DG0 field, Pa) and the blocks' numbers.

    Args:
        pad: a ``PadMesh``.
        youngs_modulus: E, Pa.  thickness: h0, m.
        degree: Lagrange degree of psi (2 makes <psi> accurate on coarse meshes).

    Returns:
        (E_eff as a DG0 Function, list of ``BlockModulus`` by component).

    Raises:
        UserError: a block with no free edge (its psi problem has no boundary condition).
    """
    from dolfinx.fem.petsc import LinearProblem

    from treadsim.errors import UserError

    mesh = pad.mesh
    comm = mesh.comm
    tdim, fdim = mesh.topology.dim, mesh.topology.dim - 1
    comp, n_comp = block_components(pad)
    V = dolfinx.fem.functionspace(mesh, ("Lagrange", degree))
    mesh.topology.create_connectivity(fdim, tdim)
    ft = pad.facet_tags
    facets = ft.indices[np.isin(ft.values, pad.drain_tags())]
    fixed = [dolfinx.fem.locate_dofs_topological(V, fdim, facets)]
    others = np.flatnonzero(comp < 0).astype(np.int32)
    if len(others):
        fixed.append(np.unique(V.dofmap.list[others].ravel()))
    fixed = np.unique(np.concatenate(fixed)).astype(np.int32)
    bc = dolfinx.fem.dirichletbc(PETSc.ScalarType(0.0), fixed, V)
    psi, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    one = dolfinx.fem.Constant(mesh, PETSc.ScalarType(1.0))
    problem = LinearProblem(ufl.inner(ufl.grad(psi), ufl.grad(v)) * ufl.dx, one * v * ufl.dx,
                            bcs=[bc], petsc_options_prefix="treadsim_gent_",
                            petsc_options={"ksp_type": "preonly", "pc_type": "lu",
                                           "pc_factor_mat_solver_type": "mumps"})
    sol = problem.solve()
    Q = dolfinx.fem.functionspace(mesh, ("DG", 0))
    q = ufl.TestFunction(Q)
    n_owned = mesh.topology.index_map(tdim).size_local
    per_cell = []
    for expr in (one, sol):
        vec = dolfinx.fem.assemble_vector(dolfinx.fem.form(expr * q * ufl.dx))
        per_cell.append(vec.array[:n_owned].copy())
    own = comp[:n_owned]
    sel = own >= 0
    area = comm.allreduce(np.bincount(own[sel], per_cell[0][sel], n_comp), op=MPI.SUM)
    ipsi = comm.allreduce(np.bincount(own[sel], per_cell[1][sel], n_comp), op=MPI.SUM)
    # a component with no constrained dof has psi = 0 nowhere: the solve is singular there
    n_fixed_local = np.zeros(n_comp)
    dof_fixed = np.zeros(V.dofmap.index_map.size_local + V.dofmap.index_map.num_ghosts, bool)
    dof_fixed[fixed] = True
    for c in range(n_comp):
        cells_c = np.flatnonzero(own == c)
        if len(cells_c):
            n_fixed_local[c] = dof_fixed[V.dofmap.list[cells_c].ravel()].sum()
    n_fixed = comm.allreduce(n_fixed_local, op=MPI.SUM)
    if np.any(n_fixed == 0):
        raise UserError("a block of the pad has no free edge (no rim, drain or channel on its "
                        "boundary): its effective modulus is undefined; drain a side")
    mean_psi = ipsi / area
    e_block = youngs_modulus * (1.0 + mean_psi / thickness**2)
    field = dolfinx.fem.Function(Q, name="effective_modulus")
    n_all = len(comp)
    values = np.full(n_all, youngs_modulus)
    values[comp >= 0] = e_block[comp[comp >= 0]]
    field.x.array[Q.dofmap.list[np.arange(n_all)].ravel()] = values
    field.x.scatter_forward()
    blocks = [BlockModulus(float(a), float(m), float(e))
              for a, m, e in zip(area, mean_psi, e_block)]
    for opt in list(PETSc.Options().getAll()):
        if opt.startswith("treadsim_gent_"):
            PETSc.Options().delValue(opt)
    return field, blocks
