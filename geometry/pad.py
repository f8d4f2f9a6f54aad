"""``PadMesh``: what a geometry build hands to the solvers and exporters.

The contract between ``treadsim.geometry`` (which makes it) and ``treadsim.solvers`` (which
reads it). Physical names: cell groups ``blocks``, ``channels_L1``, ``channels_L2``, ...;
facet groups ``rim`` (drained outer boundary), ``drain_L1``, ... (edges of drained channel
levels), ``closed`` (no-flux outer sides) and ``symmetry`` (cuts of a sector or patch).
The fluid pressure is held at 0 on ``rim`` and every ``drain_*`` group.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class PadMesh:
    """A meshed pad, distributed over ``mesh.comm``.

    Attributes:
        mesh: dolfinx mesh (2D, metres).
        cell_tags: dolfinx MeshTags of the cells (physical group tags).
        facet_tags: dolfinx MeshTags of the boundary facets.
        groups: physical name -> tag, e.g. ``{"blocks": 1, "channels_L2": 3, "rim": 10}``.
        depth: cell tag -> channel depth d added to the film, m (0 for ``blocks``).
        block_area: area of the blocks (the part that can touch), m^2.
        info: build facts: ``element_count``, ``smallest_feature_m``, ``build_time_s``, ...
    """

    mesh: object
    cell_tags: object
    facet_tags: object
    groups: dict
    depth: dict
    block_area: float
    info: dict = field(default_factory=dict)

    def drain_tags(self) -> list[int]:
        """Tags of the facet groups held at p = 0 (``rim`` and every ``drain_*``)."""
        return [t for name, t in self.groups.items() if name == "rim" or name.startswith("drain_")]
