"""PETSc options of the solvers, merged one way and passed through ``PETSc.Options``.

Every solver object that reads options owns a prefix (``treadsim_rigid0_``, ...).
``SolverOptions`` merges, in this order, the defaults of the solver, the scene's
``numerics.petsc_options`` and the command line's solver options, writes them into the PETSc
database under the prefix, and ``release`` (after the first solve, when the LU factorisation
has read its own) warns about the user's options that nothing read, then removes them.
Command-line options that are not solver options (``-log_view``, ``-options_left``, ...)
go into the database unprefixed, as PETSc's own (``apply_global_options``).
"""

from __future__ import annotations

import itertools
import sys

LINEAR_DEFAULTS = {
    "ksp_type": "preonly",
    "pc_type": "lu",
    "pc_factor_mat_solver_type": "mumps",
}
"""One MUMPS LU per linear solve."""

ITERATIVE_DEFAULTS = {
    "ksp_type": "cg",
    "ksp_norm_type": "natural",  # sqrt(r.B r), the energy norm of the error (B ~ A^-1)
    "pc_type": "gamg",
    "mg_levels_ksp_type": "richardson",  # SOR smoothing: the channels' conductance is up to
    "mg_levels_pc_type": "sor",          # 1e17 x the blocks', where Chebyshev + Jacobi
    #                                      smoothing made the preconditioner indefinite
    "pc_gamg_reuse_interpolation": True,  # same sparsity at every separation: keep the
    #                                       aggregates and prolongators, refresh the values
    "ksp_initial_guess_nonzero": True,  # a warm start from the nearest solved separation
    "ksp_max_it": 500,
}
"""CG with smoothed-aggregation AMG (GAMG, in every PETSc build) for the symmetric positive
definite pressure solves; ``ksp_rtol`` comes from the caller's accuracy (``linear_defaults``)."""

ITERATIVE_DOFS = 2_000_000
"""Unknowns from which ``linear_solver = "auto"`` takes CG + GAMG instead of MUMPS for the
reduced method's resistance solves. Measured serially (benchmarks/scale.py, docs/solver.md),
MUMPS was faster at every size tried, 1.2x-1.9x in CPU time from 13k to 1.2M dofs, so the
iterative solver is the default only beyond them, where MUMPS's fill grows as N log N."""

KSP_SHARE = 0.1
"""The error an iterative resistance solve may add to ``G = int psi dA``, as a fraction of the
table's ``numerics.table_tolerance``: ``ksp_rtol = KSP_SHARE * tolerance`` in the natural
(energy) norm. ``G`` is stationary at the solution, but a warm start makes its error first
order in the residual: measured G errors are below 0.1 rtol (tests/test_scale.py)."""


def linear_defaults(choice: str, dofs: int, tolerance: float) -> tuple[str, dict]:
    """``(solver, defaults)`` of a symmetric positive definite solve of ``dofs`` unknowns:
    ``choice`` is ``numerics.linear_solver`` (auto, direct, iterative), ``tolerance`` the
    relative accuracy the result needs (``KSP_SHARE``)."""
    solver = choice if choice != "auto" else \
        ("iterative" if dofs >= ITERATIVE_DOFS else "direct")
    if solver == "direct":  # Cholesky: 0.83 s against LU's 0.98 s CPU a solve, frog sector
        return solver, LINEAR_DEFAULTS | {"pc_type": "cholesky"}
    return solver, ITERATIVE_DEFAULTS | {"ksp_rtol": max(KSP_SHARE * tolerance, 1e-12)}


NEWTON = {
    "snes_type": "newtonls",
    "snes_linesearch_type": "basic",
    "snes_rtol": 1e-10,
    "snes_atol": 1e-12,
    "snes_stol": 1e-12,
    "snes_max_it": 25,
    "ksp_error_if_not_converged": True,
}
"""Newton on the scaled coupled system (docs/design.md s. 7), whatever its linear solver."""

DEFAULTS = NEWTON | LINEAR_DEFAULTS | {
    "mat_mumps_icntl_14": 1000,  # workspace %: the real dof's dense row and column (with a
    #                              zero diagonal when smooth) defeat MUMPS's estimate
}
"""Newton with one MUMPS LU per iteration: the transient systems' direct solver."""

AFTER_FAILED_FACTOR = {"mat_mumps_icntl_6": 5}
"""Over ``DEFAULTS`` (under the user's options) for the factor a block makes afresh after a
failed one: a maximum-product matching with its scaling (MC64), from the matrix of that
solve. Soon after the load (t0 = 1 us) a film row's pressure terms are ``t / a0`` of its
storage, ~1e-10 of the real dof's row in the same column for 10 Pa s at 100 um: MUMPS's
threshold pivoting delays every film pivot to the root front, whose workspace overflows
even at ICNTL(14) = 1000 % (INFOG(1) = -9, FACTOR_OUTMEMORY: SNES reason -100 at the first
step of a Bingham strip, of a Newtonian one of 14 Pa s). The matching puts the large
entries on the diagonal, scaled to 1, so no pivot is delayed for them. Not the default:
its permutation and scaling come from the analysis, which the later factorizations reuse,
and that of t0 fails them decades later (tests/test_compliant_hard.py at 4e7 s)."""

FILM_SPLIT, REAL_SPLIT = "film", "real"
"""The two splits of a transient system (``blocks.FilmBlock``): every field dof, and the
global real dofs (plate position or stress, tilt); options ``fieldsplit_film_*``,
``fieldsplit_real_*``."""

TRANSIENT_ITERATIVE = NEWTON | {
    "ksp_type": "fgmres",
    "ksp_rtol": 1e-6,  # Newton's own tolerances (snes_rtol, snes_atol) set the answer; 1e-6
    #                    keeps its iteration count (measured: 1e-4 adds one)
    "ksp_max_it": 300,
    "ksp_gmres_restart": 100,
    "pc_type": "fieldsplit",
    "pc_fieldsplit_type": "schur",            # the exact block factorization of
    "pc_fieldsplit_schur_fact_type": "full",  # [A b; c' d]: A^-1, then the real dofs' Schur
    #                                           complement d - c' A^-1 b, then A^-1 again
    f"fieldsplit_{FILM_SPLIT}_ksp_type": "preonly",  # A^-1 ~ one V-cycle
    f"fieldsplit_{FILM_SPLIT}_pc_type": "gamg",
    f"fieldsplit_{FILM_SPLIT}_mg_levels_ksp_type": "richardson",  # SOR smoothing, as for the
    f"fieldsplit_{FILM_SPLIT}_mg_levels_pc_type": "sor",          # tables' (ITERATIVE_DEFAULTS)
    f"fieldsplit_{FILM_SPLIT}_pc_gamg_reuse_interpolation": True,  # one sparsity all run
    f"fieldsplit_{REAL_SPLIT}_ksp_type": "gmres",  # 1 or 2 dofs: exact in 1 or 2 iterations,
    f"fieldsplit_{REAL_SPLIT}_pc_type": "none",    # one V-cycle each
}
"""FGMRES on the whole Jacobian, preconditioned by its Schur factorization in the real dofs
with GAMG for the film block (docs/solver.md, "Iterative transient solves")."""

TRANSIENT_ITERATIVE_DOFS = 2_000_000
"""Unknowns from which ``linear_solver = "auto"`` takes ``TRANSIENT_ITERATIVE`` for a
transient system. Measured serially (benchmarks/transient_solver.py, docs/solver.md), MUMPS
was faster at every size tried, 1.8x-3.4x in CPU time per step from 43k to 1.2M dofs, so the
iterative solver is the default only beyond them (as ``ITERATIVE_DOFS``), where MUMPS's fill
and memory grow as N log N and where many ranks share the film block."""


def transient_defaults(choice: str, dofs: int) -> tuple[str, dict]:
    """``(solver, defaults)`` of a transient system of ``dofs`` unknowns: ``choice`` is
    ``numerics.linear_solver`` (auto, direct, iterative)."""
    solver = choice if choice != "auto" else \
        ("iterative" if dofs >= TRANSIENT_ITERATIVE_DOFS else "direct")
    return solver, dict(DEFAULTS if solver == "direct" else TRANSIENT_ITERATIVE)

SOLVER_KEYS = ("snes_", "ksp_", "pc_", "mat_")
"""Beginnings of the options that configure a solver object (they get its prefix)."""

_COUNTER = itertools.count()


def parse_command_line(args: list[str]) -> dict:
    """PETSc options from command-line words (``["-snes_monitor", "-ksp_type", "cg"]``).

    A word starting with ``-`` is a key; the next word is its value unless it is a key too
    (a negative number counts as a value).
    """
    opts: dict = {}
    key = None
    for word in args:
        is_key = word.startswith("-") and not _is_number(word)
        if is_key:
            key = word.lstrip("-")
            opts[key] = ""
        elif key is not None:
            opts[key] = word
            key = None
        else:
            from treadsim.errors import UserError

            raise UserError(f"PETSc option value {word!r} has no option name before it")
    return opts


def _is_number(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def split_command_line(args: list[str]) -> tuple[dict, dict]:
    """``(solver options, global options)`` of the command line (see ``SOLVER_KEYS``)."""
    opts = parse_command_line(args)
    solver = {k: v for k, v in opts.items() if k.startswith(SOLVER_KEYS)}
    return solver, {k: v for k, v in opts.items() if k not in solver}


def apply_global_options(args: list[str]) -> None:
    """Put the command line's global options (``-log_view``, ``-options_left``, ...) into
    the PETSc database unprefixed; ``-log_view`` also starts PETSc's logging."""
    from treadsim.fem import PETSc

    _, glob = split_command_line(args)
    db = PETSc.Options()
    for key, value in glob.items():
        db[key] = value
    if "log_view" in glob:
        PETSc.Log.begin()


class SolverOptions:
    """The options of one solver object in the PETSc database under its own prefix.

    Args:
        name: the solver's name, e.g. ``"rigid"`` (the prefix is ``treadsim_<name><n>_``).
        defaults: the solver's defaults (``DEFAULTS``, ``LINEAR_DEFAULTS``, ...).
        scene_options: the scene's ``numerics.petsc_options``.
        command_line: the run's PETSc words (``["-snes_monitor"]``); the global ones are
            left to ``apply_global_options``.
    """

    def __init__(self, name: str, defaults: dict, scene_options: dict | None = None,
                 command_line: list[str] = ()):
        from treadsim.fem import PETSc

        self.prefix = f"treadsim_{name}{next(_COUNTER)}_"
        user = dict(scene_options or {}) | split_command_line(list(command_line))[0]
        self.options = dict(defaults) | user
        self.given = dict(self.options)
        """The options as given (kept after ``release``: summary.json's provenance)."""
        self.user_keys = list(user)
        db = PETSc.Options()
        for key, value in self.options.items():
            db[self.prefix + key] = value

    def release(self, comm) -> None:
        """Warn (rank 0, one line) about the user's options nothing read, then remove all."""
        from treadsim.fem import PETSc

        if not self.options:
            return
        db = PETSc.Options()
        unused = [k for k in self.user_keys if not db.used(self.prefix + k)]
        for key in self.options:
            db.delValue(self.prefix + key)
        self.options, self.user_keys = {}, []  # warned once
        if unused and comm.rank == 0:
            print(f"treadsim: warning: PETSc option(s) {' '.join('-' + k for k in unused)} "
                  f"not used by the solver {self.prefix.rstrip('_')}", file=sys.stderr)

    def reinstate(self, extra: dict | None = None) -> None:
        """Put the options as given, over ``extra``, back into the database until the next
        ``release``: an object that reads them again (a MUMPS factor made afresh after
        ``PCReset``) gets the same ones, not PETSc's defaults."""
        from treadsim.fem import PETSc

        db = PETSc.Options()
        self.options = dict(extra or {}) | self.given
        for key, value in self.options.items():
            db[self.prefix + key] = value
