"""``build_pad``: a scene's pad meshed by gmsh on rank 0 and distributed as a ``PadMesh``."""

from __future__ import annotations

import time
from contextlib import contextmanager

import gmsh
import numpy as np

from ..fem import MPI, dolfinx
import ufl  # noqa: E402 - after treadsim.fem (MPI ordering)
from ..scene import Geometry, Numerics
from .model import build_model, gmsh_session, mesh_model
from .pad import PadMesh
from .sizing import plan_pad


@contextmanager
def pad_session(g: Geometry, numerics: Numerics, comm=MPI.COMM_WORLD):
    """Build and mesh the pad and yield ``(PadMesh, Model or None)`` while the gmsh model still
    exists on rank 0 (for export; ``Model`` is None on other ranks). Every rank plans the pad
    first, so a SceneError (misfit, budget) is raised on all ranks before gmsh starts."""
    start = time.perf_counter()
    plan = plan_pad(g, numerics)
    plan_time = time.perf_counter() - start
    rank0 = comm.rank == 0
    with gmsh_session() if rank0 else _nothing():
        model, facts = None, None
        if rank0:
            try:
                model = build_model(g, numerics, plan)
                mesh_time = mesh_model()
                facts = (model.groups, model.depth, plan_time + model.build_time_s, mesh_time)
            except Exception as e:  # noqa: BLE001 - re-raised on every rank below
                facts = e
        facts = comm.bcast(facts, root=0)
        if isinstance(facts, Exception):
            raise facts
        groups, depth, build_time, mesh_time = facts
        start = time.perf_counter()
        data = dolfinx.io.gmsh.model_to_mesh(gmsh.model if rank0 else None, comm, 0, gdim=2)
        distribute_time = time.perf_counter() - start
        mesh = data.mesh
        data.cell_tags.name, data.facet_tags.name = "cell_tags", "facet_tags"
        areas = {name: tagged_area(mesh, data.cell_tags, tag) for name, tag in groups.items()
                 if name == "blocks" or name.startswith("channels_")}
        info = {"element_count": mesh.topology.index_map(2).size_global,
                "estimated_elements": plan.estimate, "smallest_feature_m": plan.smallest_feature,
                "build_time_s": build_time, "mesh_time_s": mesh_time,
                "distribute_time_s": distribute_time, "areas_m2": areas,
                "layout": plan.layout.facts}
        pad = PadMesh(mesh, data.cell_tags, data.facet_tags, groups, depth,
                      areas.get("blocks", 0.0), info)
        yield pad, model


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
