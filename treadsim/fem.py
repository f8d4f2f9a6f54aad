"""The one place that imports the FEniCSx stack, so that both installs work.

The PyPI wheel ``dolfinx-solver-real`` must be imported before dolfinx (it loads MPI in the
right order); Debian's ``python3-dolfinx`` needs nothing. Import this module before
``dolfinx``, ``mpi4py`` or ``petsc4py``: ``from treadsim.fem import dolfinx, MPI, PETSc``.
"""

try:
    import dolfinx_solver  # noqa: F401 - orders MPI ahead of the compiled bindings
except ImportError:  # Debian's python3-dolfinx, or a source build
    pass

import functools  # noqa: E402

import dolfinx  # noqa: E402
import dolfinx.fem.petsc  # noqa: E402,F401
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

from .interrupt import deferred  # noqa: E402

JIT_WAIT_SECONDS = 600
"""How long a process waits for a form that another process is compiling into the shared JIT
cache (every rank of a run, and the cases of a study, compile the same forms at once).
dolfinx's default, 10 s, is shorter than a large mixed form's compile on a loaded machine: the
waiting rank then fails with "JIT compilation timed out". A user's dolfinx_jit_options.json
still overrides it."""
_value, _doc = dolfinx.jit.DOLFINX_DEFAULT_JIT_OPTIONS["timeout"]
dolfinx.jit.DOLFINX_DEFAULT_JIT_OPTIONS["timeout"] = (max(_value, JIT_WAIT_SECONDS), _doc)


def _deferring(jit):
    """dolfinx's JIT with SIGINT/SIGTERM deferred (``treadsim.interrupt.deferred``): a Ctrl-C
    during a form's compilation stops the run after it, instead of killing the compiler."""
    @functools.wraps(jit)
    def compile_deferring(*args, **kwargs):
        with deferred():
            return jit(*args, **kwargs)
    return compile_deferring


dolfinx.jit.ffcx_jit = _deferring(dolfinx.jit.ffcx_jit)

__all__ = ["dolfinx", "MPI", "PETSc"]
