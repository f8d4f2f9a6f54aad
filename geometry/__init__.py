"""gmsh builders of pads with hierarchical channel networks (installed as treadsim.geometry).

Public: ``build_pad`` (a distributed ``PadMesh``), ``build_model`` (the gmsh model only, in the
caller's gmsh session), ``estimate_elements`` (the element count before meshing). See
docs/geometry.md for the kinds, placement rules and tags.
"""

from .model import build_model, gmsh_session
from .pad import PadMesh
from .sizing import estimate_elements


def build_pad(geometry, numerics, comm=None):
    """The pad meshed and distributed over ``comm`` (default COMM_WORLD), see
    ``build.build_pad``; dolfinx is imported only when this is called."""
    from .build import build_pad as build
    from ..fem import MPI

    return build(geometry, numerics, comm or MPI.COMM_WORLD)


__all__ = ["build_pad", "build_model", "estimate_elements", "gmsh_session", "PadMesh"]
