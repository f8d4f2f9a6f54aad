"""Test-only PadMesh stand-in: a structured rectangle with tagged sides (until build_pad lands)."""

from treadsim.fem import MPI, dolfinx  # noqa: F401

import numpy as np

from treadsim.geometry.pad import PadMesh

SIDE_TAGS = {"x-": 11, "x+": 12, "y-": 13, "y+": 14}


def rectangle_pad(length, width, n, drained=("x-", "x+", "y-", "y+"), comm=MPI.COMM_WORLD,
                  ny=None):
    """A length x width rectangle of blocks, n x ny cells, drained sides tagged ``rim``."""
    ny = ny or max(1, int(round(n * width / length)))
    mesh = dolfinx.mesh.create_rectangle(comm, [[0, 0], [length, width]], [n, ny],
                                         dolfinx.mesh.CellType.triangle)
    tdim = mesh.topology.dim
    ncell = mesh.topology.index_map(tdim).size_local
    cells = np.arange(ncell, dtype=np.int32)
    ct = dolfinx.mesh.meshtags(mesh, tdim, cells, np.full(ncell, 1, dtype=np.int32))
    tests = {"x-": lambda x: np.isclose(x[0], 0), "x+": lambda x: np.isclose(x[0], length),
             "y-": lambda x: np.isclose(x[1], 0), "y+": lambda x: np.isclose(x[1], width)}
    idx, val = [], []
    for side, f in tests.items():
        facets = dolfinx.mesh.locate_entities_boundary(mesh, tdim - 1, f)
        idx.append(facets)
        val.append(np.full(len(facets), 10 if side in drained else 20, dtype=np.int32))
    idx = np.concatenate(idx)
    val = np.concatenate(val)
    idx, first = np.unique(idx, return_index=True)
    val = val[first]
    ft = dolfinx.mesh.meshtags(mesh, tdim - 1, idx, val)
    groups = {"blocks": 1, "rim": 10, "closed": 20}
    return PadMesh(mesh, ct, ft, groups, {1: 0.0}, length * width)


def disc_pad(radius, size, comm=MPI.COMM_WORLD):
    """A disc of blocks meshed by gmsh (element size ``size``), its rim drained."""
    import gmsh

    from dolfinx.io import gmsh as gmshio

    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("disc")
    if comm.rank == 0:
        d = gmsh.model.occ.addDisk(0, 0, 0, radius, radius)
        gmsh.model.occ.synchronize()
        gmsh.model.addPhysicalGroup(2, [d], 1, name="blocks")
        edges = [e[1] for e in gmsh.model.getBoundary([(2, d)], oriented=False)]
        gmsh.model.addPhysicalGroup(1, edges, 10, name="rim")
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        gmsh.model.mesh.generate(2)
    data = gmshio.model_to_mesh(gmsh.model, comm, 0, gdim=2)
    gmsh.finalize()
    import math

    return PadMesh(data.mesh, data.cell_tags, data.facet_tags, {"blocks": 1, "rim": 10},
                   {1: 0.0}, math.pi * radius**2)


def smooth_closures():
    """Closures of a smooth pair: no contact, phi_p = 1."""
    from treadsim.closures import Closures, NoContact, UnitFlowFactor

    return Closures("none", "none", contact=NoContact(), flow=UnitFlowFactor(), info={})


def exponential_closures(beta, u0, e_star):
    """Closures of eq. (8): p_cont = beta E* exp(-u/u0), phi_p = 1."""
    from treadsim.closures import Closures, ExponentialContact, UnitFlowFactor

    return Closures("exponential", "none", contact=ExponentialContact(beta, u0, e_star),
                    flow=UnitFlowFactor(), info={})


def run_film(pad, closures, *, eta=1.4, p0=1.6e5, u0=1e-4, t0=1e-6, t_end=1e4, degree=1,
             tol=1e-4, outputs=()):
    """Integrate a rigid film; returns (film, levels, stats), levels incl. (t0, u0)."""
    from treadsim.solvers.integrate import Level, integrate
    from treadsim.solvers.options import DEFAULTS
    from treadsim.solvers.rigid import RigidFilm
    from treadsim.solvers.stepping import StepControl

    film = RigidFilm(pad, closures, eta, p0, degree, DEFAULTS)
    levels = [Level(t0, u0, 0.0, 0.0, False, 0)]
    stats = integrate(film, u0, t0, t_end, list(outputs), StepControl(tolerance=tol),
                      levels.append)
    return film, levels, stats


def rate_at(film, u, t=1.0):
    """du/dt (m/s) of the film at separation u from one tiny BDF1 step at time t."""
    h = 1e-7
    res = film.solve(t, 1.0 / h, -u / h, u_scale=u, u_guess=u)
    assert res.converged, res
    return -film.drain_outflow_rate() / film.area


def mean_psi_from_rate(film, u, t=1.0):
    """<psi> (m^2) of a smooth rigid pad from the solve: du/dt = -p0 u^3 / (12 eta <psi>)."""
    return -film.p0 * u**3 / (12 * film.eta * rate_at(film, u, t))


def channel_pad(block, gap, depth, length, n_block, comm=MPI.COMM_WORLD):
    """Two blocks ``block`` x ``length`` either side of a resolved channel of width ``gap``
    and depth ``depth`` (tag ``channels_L1``) along y; every side drained, so the channel
    drains through its ends. Cell edges lie on the channel edges."""
    total = 2 * block + gap
    h = block / n_block
    n_gap = max(2, int(round(gap / h)))
    xs = np.concatenate([np.linspace(0, block, n_block + 1),
                         np.linspace(block, block + gap, n_gap + 1)[1:],
                         np.linspace(block + gap, total, n_block + 1)[1:]])
    n = len(xs) - 1
    pad = rectangle_pad(total, length, n, comm=comm, ny=int(round(length / h)))
    x = pad.mesh.geometry.x
    x[:, 0] = np.interp(x[:, 0] / total * n, np.arange(n + 1), xs)
    mesh = pad.mesh
    tdim = mesh.topology.dim
    ncell = mesh.topology.index_map(tdim).size_local
    mid = dolfinx.mesh.compute_midpoints(mesh, tdim, np.arange(ncell, dtype=np.int32))
    in_gap = (mid[:, 0] > block) & (mid[:, 0] < block + gap)
    tags = np.where(in_gap, 2, 1).astype(np.int32)
    pad.cell_tags = dolfinx.mesh.meshtags(mesh, tdim, np.arange(ncell, dtype=np.int32), tags)
    pad.groups["channels_L1"] = 2
    pad.depth = {1: 0.0, 2: depth}
    pad.block_area = 2 * block * length
    return pad
