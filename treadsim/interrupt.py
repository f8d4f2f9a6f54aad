"""SIGINT and SIGTERM as a request to stop, honoured between time steps and within a solve.

A Python exception raised inside a PETSc callback is turned into a failed solve, which the
step control answers with a smaller step: that is why a plain ``KeyboardInterrupt`` does not
stop a transient run. Here the signal only sets a flag; the time loops call ``check`` once per
step attempt, outside PETSc, and ``check`` raises ``Interrupted`` on every rank of the
communicator as soon as any rank was signalled. A block model's residual asks ``signalled``
at each evaluation and ends its solve there (``solvers.blocks.FilmBlock``), so a long Newton
solve stops within one iteration. A second signal ends the process at once. While a form
compiles (``deferred``, around dolfinx's JIT: ``treadsim.fem``) the signals wait: the compiler
that the JIT starts inherits them blocked, so a Ctrl-C to the process group does not kill it
and fail the form (the run stops at its next check instead).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading

_requested: int | None = None
_installed = False


class Interrupted(Exception):
    """A run stopped by SIGINT/SIGTERM; ``exit_code`` is 128 + the signal number."""

    def __init__(self, signum: int):
        super().__init__("interrupted")
        self.signum = signum
        self.exit_code = 128 + signum


def _handler(signum, frame) -> None:
    global _requested
    if _requested is not None:
        os._exit(128 + signum)
    _requested = signum


def install() -> None:
    """Route SIGINT and SIGTERM to the flag (main thread only; elsewhere a no-op)."""
    global _installed
    if threading.current_thread() is threading.main_thread():
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, _handler)
        _installed = True


def restore() -> None:
    """Route the signals to the flag again after a library took them over in C (gmsh's and
    PETSc's initialisation install their own SIGTERM handler); a no-op unless ``install``
    was called."""
    if _installed:
        install()


@contextlib.contextmanager
def deferred():
    """SIGINT and SIGTERM blocked in this thread, and in the processes it starts, until the
    end (then delivered); a no-op unless ``install`` was called."""
    if not _installed or threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def requested() -> int | None:
    """The signal number received on this rank, or None."""
    return _requested


def signalled(comm=None) -> int:
    """The signal number any rank of ``comm`` (or this process) received, 0 for none.

    Collective when ``comm`` has more than one rank: every rank must call it at the same point.
    """
    signum = _requested or 0
    if comm is not None and comm.size > 1:
        from mpi4py import MPI

        signum = comm.allreduce(signum, op=MPI.MAX)
    return signum


def check(comm=None) -> None:
    """Raise ``Interrupted`` when any rank of ``comm`` (or this process) was signalled
    (collective as ``signalled``)."""
    if signum := signalled(comm):
        raise Interrupted(signum)
