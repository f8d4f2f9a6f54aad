"""The one place that imports the FEniCSx stack, so that both installs work.

The PyPI wheel ``dolfinx-solver-real`` must be imported before dolfinx (it loads MPI in the
right order); Debian's ``python3-dolfinx`` needs nothing. Import this module before
``dolfinx``, ``mpi4py`` or ``petsc4py``: ``from treadsim.fem import dolfinx, MPI, PETSc``.
"""

try:
    import dolfinx_solver  # noqa: F401 - orders MPI ahead of the compiled bindings
except ImportError:  # Debian's python3-dolfinx, or a source build
    pass

import dolfinx  # noqa: E402
import dolfinx.fem.petsc  # noqa: E402,F401
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

__all__ = ["dolfinx", "MPI", "PETSc"]
