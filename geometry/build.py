"""``build_pad``: a scene's pad meshed by gmsh on rank 0 and distributed as a ``PadMesh``.

A pad meshed here is written to the mesh cache (geometry/cache.py) as a dolfinx XDMF mesh, and
every rank reads its share of that file, as on a cache hit: the run that meshes and the runs that
hit get the same mesh. An entry that does not read back whole on some rank (truncated, emptied,
changed) is one warning line and meshed again. Without the cache (off, unwritable, or not seen
whole by every rank) the gmsh model is distributed from rank 0 by
``dolfinx.io.gmsh.model_to_mesh``.
"""

from __future__ import annotations

import logging
import time
from contextlib import contextmanager
from pathlib import Path

import gmsh
import numpy as np

from ..fem import MPI, dolfinx
import ufl  # noqa: E402 - after treadsim.fem (MPI ordering)
from ..errors import SceneError
from ..scene import Geometry, Numerics
from . import cache
from .model import FACET_TAGS, DRAIN_TAG, build_model, cell_group, gmsh_session, mesh_model
from .pad import PadMesh
from .sizing import plan_pad

FIELD = "geometry.mesh_file"


@contextmanager
def pad_session(g: Geometry, numerics: Numerics, comm=MPI.COMM_WORLD, keep_model: bool = False):
    """Build and mesh the pad (or read it: ``geometry.mesh_file``, the mesh cache) and yield
    ``(PadMesh, Model or None)``. ``keep_model``: keep the pad's gmsh model in rank 0's session
    while the caller uses it (gmsh exports; a cache hit opens the entry's .msh); else it is
    cleared before the mesh is read. ``Model`` is None on other ranks and when the mesh was not
    built here. Every rank plans the pad first, so a SceneError (misfit, budget) is raised on
    all ranks before gmsh starts."""
    start = time.perf_counter()
    plan = plan_pad(g, numerics)
    plan_time = time.perf_counter() - start
    rank0 = comm.rank == 0
    given = g.mesh_file
    if given is not None and given.endswith(".xdmf"):
        if keep_model:
            raise SceneError(FIELD, given, "an XDMF mesh exports to xdmf only (the gmsh formats "
                             "need a .msh)")
        if not _everywhere(comm, Path(given)):
            raise SceneError(FIELD, given, "is not a file on every rank")
    key = cache.mesh_key(g, numerics) if given is None else None
    files = (cache.XDMF, cache.H5, *([cache.MSH] if keep_model else []))
    cached, damaged = _read_back(comm, key, files)
    if damaged is not None and rank0:
        logging.getLogger("treadsim").warning(f"mesh cache: {damaged}: meshing the pad again")
    with gmsh_session() if rank0 else _nothing():
        model, facts = None, None
        if rank0:
            try:
                model, facts = _on_rank0(g, numerics, plan, plan_time, key, cached, keep_model)
            except Exception as e:  # noqa: BLE001 - re-raised on every rank below
                facts = e
        facts = comm.bcast(facts, root=0)
        if isinstance(facts, Exception):
            raise facts
        groups, depth, build_time, mesh_time, source, xdmf = facts
        if xdmf is not None and source == "meshed" and \
                _read_back(comm, key, (cache.XDMF, cache.H5))[0] is None:
            xdmf = None  # a cache folder that is not shared by every rank's host
        start = time.perf_counter()
        if xdmf is not None:
            if rank0 and not keep_model:
                gmsh.clear()
            mesh, cell_tags, facet_tags = read_xdmf(xdmf, comm)
            if source == "file":
                groups, depth = xdmf_groups(comm, cell_tags, facet_tags, plan, xdmf)
        else:
            data = dolfinx.io.gmsh.model_to_mesh(gmsh.model if rank0 else None, comm, 0, gdim=2)
            mesh, cell_tags, facet_tags = data.mesh, data.cell_tags, data.facet_tags
        distribute_time = time.perf_counter() - start
        cell_tags.name, facet_tags.name = "cell_tags", "facet_tags"
        areas = {name: tagged_area(mesh, cell_tags, tag) for name, tag in groups.items()
                 if name == "blocks" or name.startswith("channels_")}
        if source == "file":
            check_fits(plan.layout, mesh, areas.get("blocks", 0.0), g.mesh_file)
        info = {"element_count": mesh.topology.index_map(2).size_global,
                "estimated_elements": plan.estimate, "smallest_feature_m": plan.smallest_feature,
                "build_time_s": build_time, "mesh_time_s": mesh_time,
                "distribute_time_s": distribute_time, "mesh_source": source, "areas_m2": areas,
                "layout": plan.layout.facts}
        pad = PadMesh(mesh, cell_tags, facet_tags, groups, depth, areas.get("blocks", 0.0), info)
        yield pad, model


def _on_rank0(g: Geometry, numerics: Numerics, plan, plan_time: float, key, facts,
              keep_model: bool):
    """``(Model or None, (groups, depth, build s, mesh s, source, XDMF path or None))``: the
    pad read from ``geometry.mesh_file`` (source ``file``; a .msh is opened into the gmsh
    session, an XDMF's groups come from its tags once read), taken from the mesh cache
    (``cache``: ``facts``, the entry's, read back on every rank), or built, meshed and stored in
    the cache (``meshed``; the path is None when it could not be stored, the gmsh model is then
    distributed)."""
    start = time.perf_counter()
    if g.mesh_file is not None:
        if g.mesh_file.endswith(".xdmf"):
            return None, (None, None, plan_time, 0.0, "file", g.mesh_file)
        groups, depth = read_msh(g.mesh_file, plan)
        return None, (groups, depth, plan_time, time.perf_counter() - start, "file", None)
    if facts is not None:
        folder = cache.entry(key)
        if keep_model:
            gmsh.open(str(folder / cache.MSH))
        return None, (facts["groups"], facts["depth"], plan_time, time.perf_counter() - start,
                      "cache", str(folder / cache.XDMF))
    model = build_model(g, numerics, plan)
    mesh_time = mesh_model()
    folder = cache.store(key, write_entry, model.groups, model.depth, mesh_time)
    return model, (model.groups, model.depth, plan_time + model.build_time_s, mesh_time,
                   "meshed", str(folder / cache.XDMF) if folder is not None else None)


def write_entry(folder: Path) -> None:
    """The meshed gmsh model as a cache entry's ``pad.xdmf`` (a serial dolfinx mesh, its
    ``cell_tags`` and ``facet_tags``) and ``pad.msh`` (binary: exact coordinates). Rank 0."""
    data = dolfinx.io.gmsh.model_to_mesh(gmsh.model, MPI.COMM_SELF, 0, gdim=2)
    data.cell_tags.name, data.facet_tags.name = "cell_tags", "facet_tags"
    write_xdmf(folder / cache.XDMF, data.mesh, data.cell_tags, data.facet_tags)
    del data
    binary = gmsh.option.getNumber("Mesh.Binary")
    gmsh.option.setNumber("Mesh.Binary", 1)
    try:
        gmsh.write(str(folder / cache.MSH))
    finally:
        gmsh.option.setNumber("Mesh.Binary", binary)


def write_xdmf(path: Path, mesh, cell_tags, facet_tags) -> None:
    """The mesh with its cell and facet tags (collective over ``mesh.comm``)."""
    mesh.topology.create_connectivity(mesh.topology.dim - 1, mesh.topology.dim)
    with dolfinx.io.XDMFFile(mesh.comm, str(path), "w") as f:
        f.write_mesh(mesh)
        f.write_meshtags(cell_tags, mesh.geometry)
        f.write_meshtags(facet_tags, mesh.geometry)


def read_xdmf(path: str, comm) -> tuple:
    """``(mesh, cell_tags, facet_tags)`` from an XDMF file with the grids ``mesh``,
    ``cell_tags`` and ``facet_tags`` (``write_xdmf``), each rank reading its share."""
    try:
        with dolfinx.io.XDMFFile(comm, str(path), "r") as f:
            mesh = f.read_mesh(ghost_mode=dolfinx.mesh.GhostMode.none, name="mesh")
            cell_tags = f.read_meshtags(mesh, "cell_tags")
            mesh.topology.create_connectivity(mesh.topology.dim - 1, mesh.topology.dim)
            facet_tags = f.read_meshtags(mesh, "facet_tags")
    except RuntimeError as e:
        raise SceneError(FIELD, str(path), "needs the grids 'mesh', 'cell_tags' and "
                         f"'facet_tags' (treadsim mesh --format xdmf writes them): {e}") from None
    return mesh, cell_tags, facet_tags


def read_msh(path: str, plan) -> tuple[dict, dict]:
    """Open a user's .msh into the gmsh session: its physical groups (name -> tag, the names
    and tags of docs/geometry.md) and the depth of each cell group from the scene's levels
    (``plan.layout.depths``). SceneError naming ``geometry.mesh_file`` when it cannot be read or
    its groups do not fit the pad."""
    try:
        gmsh.open(path)
    except Exception as e:  # noqa: BLE001 - gmsh raises a bare Exception
        raise SceneError(FIELD, path, f"gmsh cannot read it ({e})") from None
    groups = {gmsh.model.getPhysicalName(dim, tag): tag
              for dim, tag in gmsh.model.getPhysicalGroups()}
    cells = {gmsh.model.getPhysicalName(2, tag): tag for _, tag in gmsh.model.getPhysicalGroups(2)}
    return groups, _depths(path, plan, cells, groups)


def xdmf_groups(comm, cell_tags, facet_tags, plan, path: str) -> tuple[dict, dict]:
    """The groups (name -> tag) and depths of a read XDMF pad from the tag values on every rank
    (the tags of docs/geometry.md name the groups); SceneError when they do not fit the pad."""
    values = [sorted(set().union(*comm.allgather(set(np.unique(t.values).tolist()))))
              for t in (cell_tags, facet_tags)]
    cells = {}
    for tag in values[0]:
        name = cell_group(tag - 1)[0] if tag >= 1 else f"tag {tag}"
        cells[name] = tag
    facet_names = {t: n for n, t in FACET_TAGS.items()}
    groups = dict(cells)
    for tag in values[1]:
        name = facet_names.get(tag) or (f"drain_L{tag - DRAIN_TAG}" if tag > DRAIN_TAG else None)
        if name is None:
            raise SceneError(FIELD, path, f"has the facet tag {tag}; allowed: "
                             + ", ".join(f"{t} ({n})" for t, n in sorted(facet_names.items()))
                             + f", {DRAIN_TAG} + k (drain_Lk) (docs/geometry.md)")
        groups[name] = tag
    return groups, _depths(path, plan, cells, groups)


def _depths(path: str, plan, cells: dict, groups: dict) -> dict:
    """Cell tag -> channel depth (m) of a given mesh's cell groups (name -> tag), checked
    against the pad's levels; SceneError naming ``geometry.mesh_file`` when they do not fit."""
    allowed = {cell_group(level): plan.layout.depths.get(level, 0.0)
               for level in [0, *plan.layout.depths]}
    depth = {}
    for name, tag in cells.items():
        if (name, tag) not in allowed:
            raise SceneError(FIELD, path, f"has the cell group {name!r} (tag {tag}); allowed: "
                             + ", ".join(f"{n!r} (tag {t})" for n, t in allowed)
                             + " (docs/geometry.md)")
        depth[tag] = allowed[name, tag]
    if "blocks" not in cells or not any(n == "rim" or n.startswith("drain_") for n in groups):
        raise SceneError(FIELD, path, "needs the physical groups 'blocks' and 'rim' or a "
                         "'drain_Lk' (docs/geometry.md)")
    return depth


FIT_TOLERANCE = 0.01
"""A given mesh's extent and block area may differ from the scene's pad by this fraction of
its size, beyond what its curved edges allow (between their chords and the arcs)."""


def check_fits(layout, mesh, block_area: float, path: str) -> None:
    """SceneError naming ``geometry.mesh_file`` unless the mesh spans the scene's pad (its
    bounding box) and its ``blocks`` group has the pad's block area (m^2): a mesh of another
    pad would run as this scene. A curved edge may lie anywhere between its chord and its
    arc, and ``FIT_TOLERANCE`` more."""
    x = mesh.geometry.x
    have = [mesh.comm.allreduce(f(x[:, i], initial=init), op=op) for i in (0, 1)
            for f, init, op in ((np.min, np.inf, MPI.MIN), (np.max, -np.inf, MPI.MAX))]
    chords, arcs = _outline(layout, False), _outline(layout, True)
    size = max(arcs[0][1] - arcs[0][0], arcs[0][3] - arcs[0][2])
    fits = all(min(a, b) - FIT_TOLERANCE * size <= v <= max(a, b) + FIT_TOLERANCE * size
               for v, a, b in zip(have, chords[0], arcs[0]))
    lo, hi = sorted((chords[1], arcs[1]))
    if not (fits and lo * (1 - FIT_TOLERANCE) <= block_area <= hi * (1 + FIT_TOLERANCE)):
        def box(b):
            return f"x {b[0]:.4g}..{b[1]:.4g} m, y {b[2]:.4g}..{b[3]:.4g} m"
        raise SceneError(FIELD, path, f"is another pad: it spans {box(have)} with blocks of "
                         f"{block_area:.4g} m^2, the scene's pad {box(arcs[0])} with blocks of "
                         f"{arcs[1]:.4g} m^2 (give the mesh of this scene's geometry)")


def _outline(layout, arcs: bool) -> tuple[list, float]:
    """The layout's bounding box ``[x0, x1, y0, y1]`` (m) and block area (m^2), with its
    curved edges as arcs (16 points along each, the shorter arc as ``Layout.area`` takes it),
    or as chords."""
    points, area = [], 0.0
    for face in layout.faces:
        for a, b in layout.edges(face):
            points.append(layout.points[a])
            if arcs and (a, b) in layout.arcs:
                (xa, ya), (xb, yb) = layout.points[a], layout.points[b]
                xc, yc = layout.points[layout.arcs[a, b]]
                start = np.arctan2(ya - yc, xa - xc)
                turn = (np.arctan2(yb - yc, xb - xc) - start + np.pi) % (2 * np.pi) - np.pi
                r = np.hypot(xa - xc, ya - yc)
                points += [(xc + r * np.cos(start + s * turn), yc + r * np.sin(start + s * turn))
                           for s in np.linspace(0, 1, 16)]
        if face.level == 0 and not face.hole:
            area += layout.area(face) if arcs else sum(
                0.5 * (layout.points[a][0] * layout.points[b][1]
                       - layout.points[b][0] * layout.points[a][1])
                for a, b in layout.edges(face))
    xy = np.array(points)
    return [float(f(xy[:, i])) for i in (0, 1) for f in (np.min, np.max)], area


def _read_back(comm, key: str | None, files) -> tuple[dict | None, str | None]:
    """The cache entry of ``key`` as every rank reads it back (``cache.read_back``; a rank may
    see another cache folder, e.g. a node-local one): ``(this rank's facts, or None unless it
    is whole on every rank; what is damaged on the first rank that found it so, or None)``.
    Collective."""
    facts, why = cache.read_back(key, files) if key is not None else (None, None)
    views = comm.allgather((facts is not None, why)) if comm.size > 1 else [(facts is not None,
                                                                                why)]
    whole = all(ok for ok, _ in views)
    return facts if whole else None, next((w for _, w in views if w is not None), None)


def _everywhere(comm, path: Path | None) -> bool:
    """Whether ``path`` is a file on every rank."""
    return comm.allreduce(path is not None and Path(path).is_file(), op=MPI.LAND)


def build_pad(g: Geometry, numerics: Numerics, comm=MPI.COMM_WORLD) -> PadMesh:
    """The scene's pad meshed (gmsh on rank 0) and distributed over ``comm``.

    Raises SceneError when the layout does not fit or the estimate exceeds
    ``numerics.element_budget``, before anything is meshed.
    """
    with pad_session(g, numerics, comm) as (pad, _):
        return pad


def tagged_area(mesh, cell_tags, tag: int) -> float:
    """Area (m^2) of the cells with ``tag``, summed over all ranks."""
    dx = ufl.Measure("dx", domain=mesh, subdomain_data=cell_tags)
    form = dolfinx.fem.form(dolfinx.fem.Constant(mesh, np.float64(1.0)) * dx(tag))
    return mesh.comm.allreduce(dolfinx.fem.assemble_scalar(form), op=MPI.SUM)


@contextmanager
def _nothing():
    yield None
