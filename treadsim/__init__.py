"""treadsim: squeeze-out of fluid from soft contacts with hierarchical drainage channels.

Subpackages: ``treadsim.geometry`` (gmsh pads), ``treadsim.solvers`` (dolfinx/PETSc).
Modules here: ``scene`` (scene files), ``units``, ``errors``, the closures and the command line.
"""

__version__ = "0.1.0"
