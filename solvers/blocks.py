"""Block models: what a block over the film is, as the time loop and the run driver see it.

A block model couples the film rows (``treadsim/physics/film.py``) with its own structure
rows, and solves one time level at a time. Three exist: the rigid plate (``rigid.RigidFilm``:
one separation u for the whole block, a force balance), the Winkler layer
(``compliant.CompliantFilm``: a nodal separation field, a layer balance per node and a plate
stress) and the 3D elastic body on it (``elastic_film.ElasticFilm``). Mass-conserving
cavitation is a part each of them builds (``cavitation.Cavitation``). ``BlockModel`` is the
protocol they implement: its ``SteppedState`` half is what the one time loop
(``integrate.integrate``) uses, its ``Reported`` half what the run driver
(``treadsim/run.py``) and the writer (``treadsim/outputs/run_output.py``) use. ``FilmBlock``
holds what they share (the drains, the SNES with its options, the consistent outflow).

Where to add a block model: a class deriving from
``FilmBlock`` that builds its unknowns, writes its film rows from ``treadsim/physics/film.py``
(``storage(dh/dtau, v) + t * transport(fluxes, v)``, the fluxes from ``flux_terms`` applied to
the ``FilmFields`` of its gap and pressure) and adds its own rows (for a 3D body: the
displacement of the body, the gap ``h = u + d`` from its contact face), then calls
``setup_problem``. It implements the ``BlockModel`` methods (initial state, one step,
save/restore, error norm; a row of the time series, the fields to snapshot, its summary facts)
and is one builder in ``solvers/structures.py``'s ``STRUCTURES``, chosen by the resolved
``effects.block``.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from treadsim import interrupt
from treadsim.fem import MPI, PETSc, dolfinx  # noqa: F401 - import order (treadsim.fem)

from dolfinx.fem.petsc import NonlinearProblem, assemble_residual, assign  # noqa: E402

from treadsim.physics.film import FilmFields, drain_condition  # noqa: E402
from treadsim.physics.friction import friction  # noqa: E402

from .options import (AFTER_FAILED_FACTOR, FILM_SPLIT, REAL_SPLIT, SolverOptions,  # noqa: E402
                      transient_defaults)
from .stepping import History, bdf_coefficients  # noqa: E402


CONTINUATION_STEP = 10.0
"""Factor by which a non-Newtonian continuation lowers the gradient floor per solve."""
CAVITATION_MAX_IT = 60
"""Newton iterations allowed to a cavitating solve (``snes_max_it``)."""
SLOT_OPTIONS = {"snes_linesearch_type": "bt", "snes_max_it": 60}
"""PETSc options of a film with the coupled slot law (``physics.film.SlidingSlot``): where
sliding starts, its flux changes abruptly (plugs yield), so Newton's full steps overshoot;
backtracking on the residual's norm converges (some 20 iterations at the onset, a few after)."""
CAVITATED = 1e-9
"""A vertex is cavitated where theta < 1 - CAVITATED (``cavitated_area_ratio``)."""

SLIDING_COLUMNS = ("sliding_distance_m", "friction_force_n", "normal_force_n",
                   "friction_coefficient", "min_fluid_pressure_pa", "max_fluid_pressure_pa",
                   "cavitated_area_ratio")
"""timeseries.csv columns of a sliding block (docs/sliding.md)."""


def sliding_row(sliding: tuple[float, float, float], t: float, contact_load: float,
                fluid_load: float, drag: float, pressure_range: tuple[float, float],
                cavitated_area_ratio: float = 0.0, disjoining_load: float = 0.0) -> dict:
    """The ``SLIDING_COLUMNS`` of a level at time ``t`` (s).

    Args:
        sliding: (velocity m/s, start s, contact_coefficient).
        contact_load: A_blocks p_cont, N.  fluid_load: int p dA, N.
        drag: the film's drag on the substrate, int theta eta U/h + (h/2) dp/dx dA, N: the
            block's whole horizontal fluid force (docs/sliding.md).
        pressure_range: (min, max) of the fluid pressure, Pa.
        disjoining_load: the load a disjoining film carries, int Pi dA, N.

    ``friction_force_n`` is F_x, the force along +x (the substrate's direction) on the block
    (``physics.friction.friction``); ``normal_force_n`` is F_N = fluid_load + contact_load +
    disjoining_load; ``friction_coefficient`` is F_x / F_N (None while F_N <= 0, and up to
    the start: nothing slides yet).
    """
    velocity, start, mu_contact = sliding
    normal = fluid_load + contact_load + disjoining_load
    force = friction(contact_load, drag, mu_contact)
    return {"sliding_distance_m": velocity * max(0.0, t - start),
            "friction_force_n": force, "normal_force_n": normal,
            "friction_coefficient": force / normal if normal > 0 and t > start else None,
            "min_fluid_pressure_pa": pressure_range[0],
            "max_fluid_pressure_pa": pressure_range[1],
            "cavitated_area_ratio": cavitated_area_ratio}


FRACTION_LEVELS = "(History of the accepted log times, [(theta, gap)], pending t0 level)"
"""The BDF history of the stored fluid ``theta h`` (mass-conserving cavitation,
docs/sliding.md) is plain data, so that a checkpoint (treadsim/checkpoint.py) keeps it as a
block attribute: the accepted levels' nodal theta with their gap above ``h_s + d`` (m: u, a
number or a nodal array), newest last, at most three, and the t0 level until it is accepted.
A block model starts it at t0 (``fraction_start``), asks ``fraction_rest`` before each solve
and ``fraction_accept``s each accepted level; the weights are the integrator's (those of the
same accepted log times, each ``ln t`` of its level's time as the integrator keeps them, so
equal to the bit), checked against the step's ``a0``."""


def fraction_start(t0: float = 1.0, gap=None) -> tuple:
    """No level yet; the first one (accepted next) at ``t0`` (s) with ``gap`` (None: none)."""
    return (History(), [], None if gap is None else (math.log(t0), gap))


def fraction_rest(levels: tuple, t: float, a0: float, theta: np.ndarray, gap_before) -> tuple:
    """``(sum_k c_k theta_k, sum_k c_k theta_k gap_k)`` over the stored levels (k >= 1) of the
    step to ``t`` (s) with BDF weight ``a0``; without levels (a single solve), implicit Euler
    from ``theta`` at ``gap_before``."""
    times, stored, _ = levels
    if not stored:
        c, stored = [a0, -a0], [(theta.copy(), gap_before)]
    else:
        c, _ = bdf_coefficients(times, math.log(t) - times.tau[-1])
        if not np.isclose(c[0], a0, rtol=1e-9):
            raise RuntimeError(f"theta's BDF weight {c[0]:g} is not the step's {a0:g}")
    newest_first = stored[::-1]
    return (sum(ci * th for ci, (th, _) in zip(c[1:], newest_first)),
            sum(ci * th * g for ci, (th, g) in zip(c[1:], newest_first)))


def fraction_accept(levels: tuple, t: float, theta: np.ndarray, gap) -> tuple:
    """The levels with an accepted one at ``t`` (s) added (the pending t0 level first)."""
    times, stored, pending = levels
    tau, gap = pending or (math.log(t), gap)
    times.push(tau, 0.0)
    return (times, (stored + [(theta.copy(), gap)])[-3:], None)


@dataclass
class SolveResult:
    """Outcome of one coupled solve.

    Attributes:
        converged: SNES converged reason > 0 and a finite state.
        reason: SNES converged reason.
        snes_iterations: Newton iterations.
        ksp_iterations: linear iterations summed over the Newton iterations.
        residual: final scaled residual 2-norm.
    """

    converged: bool
    reason: int
    snes_iterations: int
    ksp_iterations: int
    residual: float


@dataclass
class Level:
    """One accepted time level.

    Attributes:
        t: time, s.
        u: the block's state: the separation (m), a number (rigid) or a nodal array.
        outflow_rate: consistent drain outflow, m^3/s.
        outflow: drain outflow integrated from t0, m^3.
        output: True when ``t`` is a requested output time.
        snes_iterations: Newton iterations of this step.
    """

    t: float
    u: object
    outflow_rate: float
    outflow: float
    output: bool
    snes_iterations: int


class SteppedState(Protocol):
    """The time loop's view of a block model (``integrate.integrate``): solve, save/restore,
    error norm, and the outflow that the loop integrates."""

    comm: object

    def initial_state(self, u0: float, t0: float, stats) -> object:
        """The state at ``t0`` for an initial film ``u0`` (m) (solved when it must be)."""

    def solve_step(self, t: float, a0: float, history, u_n, prediction) -> SolveResult:
        """Solve the level at ``t`` (s) for the BDF rate ``du/dtau = a0 u + history``, from
        the accepted state ``u_n`` with the predictor's ``prediction`` as the guess."""

    def state(self) -> object:
        """The state of the last solve (a copy): u (m), a number or a nodal array."""

    def admissible(self, state) -> bool:
        """Whether a converged state is physical (e.g. u > 0)."""

    def error(self, history, h: float, state) -> float:
        """Relative local error of a step of log-time ``h`` to ``state`` (same on all ranks)."""

    def save(self) -> None:
        """Keep the last accepted solution (the starting point of the next attempt)."""

    def restore(self) -> None:
        """Go back to the saved solution after a rejected attempt."""

    def step_failure(self, why: str, t: float, u_n, result: SolveResult, min_step: float):
        """The ``StepFailure`` that ends a run no step size could continue."""

    def drain_outflow_rate(self) -> float:
        """Consistent drain outflow of the last solve, m^3/s."""


class Reported(Protocol):
    """The run driver's and the writer's view of a method (``treadsim/run.py``,
    ``treadsim/outputs/run_output.py``); the reduced method (``reduced.ReducedFilm``) has
    this half only."""

    columns: tuple
    """Columns of timeseries.csv beyond the common ones."""
    snapshot_name: str
    """Stem of the snapshot file (``pressure``: ``pressure.bp``)."""
    dofs: int

    def row(self, level: Level) -> dict:
        """The time series' quantities at an accepted level: ``separation_m``,
        ``contact_area_ratio`` (or None), ``contact_pressure_pa``, ``fluid_pressure_pa``,
        ``fluid_volume_m3`` (block means, SI) and the values of ``columns``."""

    def field_spaces(self) -> dict:
        """Name -> function space of the fields to snapshot."""

    def fields(self, level: Level) -> dict:
        """Name -> dolfinx Function (SI) of the fields at an accepted level (the last)."""

    def facts(self) -> dict:
        """The method's own numbers for summary.json, as ``{section: {...}}`` (may be empty)."""

    def structure_numbers(self) -> dict:
        """Numbers the built structure adds to its effect's ``numbers`` in summary.json (a
        compliant layer's blocks and moduli; may be empty)."""

    def given_options(self) -> dict | None:
        """The PETSc options the method's solver was given (summary.json's provenance)."""

    profile: tuple | None
    """``(axis label, log scale)`` of the centre-line profiles of ``sample`` (None: none)."""
    line_samples: object
    """None, or a method ``(points) -> {column: values}`` of ``centre_line.csv``."""

    def body_field_spaces(self) -> dict:
        """Name -> function space of a 3D body's snapshot fields (``body.bp``; may be empty)."""

    def close(self) -> None:
        """Free the method's PETSc objects now, on every rank at once (the run driver's last
        call: a MUMPS factor's destruction is collective)."""


class BlockModel(SteppedState, Reported, Protocol):
    """A block over the film: stepped by the one time loop, reported by the one writer."""


class FilmBlock:
    """Shared machinery of the block models: closures at the Newton iterate, the drained
    facets, one SNES over the mixed unknowns with prefixed options, the consistent outflow.

    A subclass calls ``setup_problem`` once its forms are built, and implements
    ``_update_closures`` (the closures at the current iterate) and ``_film_row_step`` (its
    film rows are ``[du/dtau + t div q] * step / (u_s A_blocks)``: the step factor, 1 or
    ``1 / a0``).
    """

    columns: tuple = ()
    law = None
    """The fluid's ``physics.rheology.FlowLaw`` (None: Newtonian)."""
    regularization = None
    """A dolfinx Constant multiplying the law's gradient floor in the film's ``FilmFields``
    (1 in every answer; ``snes_solve`` raises it for a continuation), None: no law needs it."""
    slot = None
    """The film's ``physics.film.SlidingSlot`` (a sliding non-Newtonian film: updated at each
    Newton iterate, before the residual), None: none."""
    snapshot_name = "pressure"
    profile: tuple | None = None
    """``(axis label, log scale)`` of the centre-line profiles of ``sample`` (None: none)."""
    line_samples = None
    """``centre_line.csv``'s columns (the elastic block's method); None: no such file."""

    def structure_numbers(self) -> dict:
        return {}

    def given_options(self) -> dict | None:
        return self._options.given

    def body_field_spaces(self) -> dict:
        return {}

    def film_fields(self, flow_factor, cavitation) -> FilmFields:
        """The film's ``FilmFields`` from the block's gap ``self.gap`` (m), pressure
        ``p0 P`` (Pa), ``flow_factor``, viscosity, time, regularization and, with the
        ``cavitation`` part (``cavitation.Cavitation``; None: a full film), its fluid fraction
        with the cells' streamwise size."""
        return FilmFields(gap=self.gap, pressure=self.p0 * self.P, flow_factor=flow_factor,
                          viscosity=self.eta, time=self.t, regularization=self.regularization,
                          fraction=None if cavitation is None else cavitation.theta,
                          streamwise_size=None if cavitation is None
                          else streamwise_size(self.pad.mesh))

    def setup_problem(self, forms, unknowns, pressure_space, name: str, options: dict,
                      scene_options: dict | None, command_line: list[str], reals=(),
                      linear_solver: str = "direct", iterative_options: dict | None = None
                      ) -> None:
        """The SNES of ``forms`` in ``unknowns`` with ``p = 0`` on the drains of
        ``pressure_space`` (the first unknown), options: the defaults of ``linear_solver``
        (``numerics.linear_solver``, ``options.transient_defaults``) | ``options`` | scene |
        command line. ``reals``: the unknowns in real spaces (one global dof each), the
        ``REAL_SPLIT`` of the iterative solver; ``iterative_options``: the model's own over
        the iterative defaults."""
        self.forms, self.unknowns = forms, unknowns
        bc, self.drain_dofs = drain_condition(self.pad, pressure_space)
        size = sum(u.function_space.dofmap.index_map.size_global
                   * u.function_space.dofmap.index_map_bs for u in unknowns)
        self.linear_solver, defaults = transient_defaults(linear_solver, size)
        """``direct`` or ``iterative``: what ``numerics.linear_solver`` chose."""
        if self.linear_solver == "iterative":
            defaults |= iterative_options or {}
        self._options = SolverOptions(name, defaults | options, scene_options, command_line)
        self.problem = NonlinearProblem(forms, unknowns, bcs=[bc], kind="mpi",
                                        petsc_options_prefix=self._options.prefix)
        self.problem.solver.setFromOptions()
        self._set_splits(unknowns, reals)
        ctx = {"u": unknowns, "residual": self.problem.F, "jacobian": self.problem.J,
               "bcs": [bc]}
        if (blocks := self.problem.b.getAttr("_blocks")) is not None:
            ctx["_blocks"] = blocks
        self._ctx = ctx
        # through a weak reference: the SNES holding this block's method would be a reference
        # cycle through PETSc that Python's collector cannot see, keeping every block a
        # process made alive with its forms, meshes and ~18 MPI communicators (MPICH has
        # 2046: the test suite, making blocks in one process, ran out of them and ended with
        # exit status 15, MPI_ERR_OTHER, at test 573 of 581)
        residual = weakref.WeakMethod(self._residual)
        self.problem.solver.setFunction(lambda snes, x, b: residual()(snes, x, b),
                                        self.problem.b)
        im = pressure_space.dofmap.index_map
        n_owned = im.size_local * pressure_space.dofmap.index_map_bs
        self._owned_drains = self.drain_dofs[self.drain_dofs < n_owned]
        self._film_vec = dolfinx.fem.petsc.create_vector(pressure_space)

    def _set_splits(self, unknowns, reals) -> None:
        """The index sets of ``FILM_SPLIT`` (every field's dofs) and ``REAL_SPLIT`` (the
        ``reals``') in the monolithic matrix, when its PC is a field split.

        Every rank makes both, with the rows it owns: the real dofs belong to one rank, and
        an index set made only there (IS creation and ``PCFieldSplitSetIS`` are collective)
        left the other ranks in the SNES's first residual while that one waited in the IS's
        layout: the hang of benchmarks/fieldsplit_hang.py."""
        pc = self.problem.solver.getKSP().getPC()
        if pc.getType() != PETSc.PC.Type.FIELDSPLIT:
            return
        owned = self.problem.b.getAttr("_blocks")[0]  # field i: [owned[i], owned[i+1]) locally
        start = self.problem.A.getOwnershipRange()[0]
        real = [any(u is r for r in reals) for u in unknowns]
        rows = [np.concatenate([np.arange(owned[i], owned[i + 1]) for i in range(len(unknowns))
                                if real[i] == want]).astype(PETSc.IntType) + start
                for want in (False, True)]
        self._splits = [PETSc.IS().createGeneral(r, comm=self.comm) for r in rows]
        pc.setFieldSplitIS((FILM_SPLIT, self._splits[0]), (REAL_SPLIT, self._splits[1]))
        self.problem.solver.setFromOptions()

    def close(self) -> None:
        """Destroy the SNES, its matrix and vectors and the film's own vectors and index sets
        (collective: a MUMPS factor); remove its options (reinstated after a failed solve)."""
        self._options.release(self.comm)
        p = self.problem
        for obj in (p.solver, p.A, p.b, p.x, p.P_mat, self._film_vec,
                    *getattr(self, "_splits", ())):
            if obj is not None:
                obj.destroy()

    def _residual(self, snes, x, b):
        if signum := interrupt.signalled(self.comm):  # end the solve here, on every rank
            raise interrupt.Interrupted(signum)  # at once (_snes_once raises it outside PETSc)
        dolfinx.la.petsc._ghost_update(x, PETSc.InsertMode.INSERT, PETSc.ScatterMode.FORWARD)
        assign(x, self.unknowns)
        self._update_closures()
        if self.slot is not None:
            self.slot.update()
        assemble_residual(snes, x, b, **self._ctx)

    def _update_closures(self) -> None:
        raise NotImplementedError

    def _film_row_step(self) -> float:
        raise NotImplementedError

    def snes_solve(self) -> tuple[int, int, int, float]:
        """One SNES solve: ``(reason, Newton iterations, linear iterations, residual norm)``
        (reason -100 when PETSc raised). The options are released after the first.

        A non-Newtonian film whose solve fails (the first one starts from p = 0, where a
        power law's conductance is 0 or infinite) is solved again from the same start along
        ``continuation_floors``: the gradient floor raised to the law's gradient scale
        (a nearly Newtonian film for |grad p| below it), then lowered by ``CONTINUATION_STEP``
        per solve back to the scene's; the counts add up."""
        start = [u.x.array.copy() for u in self.unknowns]
        result = self._snes_once()
        floors = self.continuation_floors()
        if result[0] > 0 or not floors:
            return result
        for unknown, values in zip(self.unknowns, start):
            unknown.x.array[:] = values
        iterations, linear = result[1], result[2]
        for floor in floors:
            self.regularization.value = floor
            result = self._snes_once()
            iterations, linear = iterations + result[1], linear + result[2]
            if result[0] <= 0:
                break
        self.regularization.value = 1.0
        return result[0], iterations, linear, result[3]

    def continuation_floors(self) -> list[float]:
        """The multipliers of the gradient floor a failed non-Newtonian solve continues along,
        from ``1 / regularization`` (the floor at the gradient scale) down to 1; empty for a
        Newtonian film."""
        if self.regularization is None or self.law is None or self.law.linear:
            return []
        top = 1.0 / self.law.regularization
        count = int(np.ceil(np.log(top) / np.log(CONTINUATION_STEP) - 1e-9))
        return [top / CONTINUATION_STEP ** k for k in range(count)] + [1.0]

    def _snes_once(self) -> tuple[int, int, int, float]:
        snes = self.problem.solver
        reset = False
        try:
            self.problem.solve()
            reason = snes.getConvergedReason()
        except PETSc.Error:  # a failed factorization (the next solve factors afresh), or
            reason = -100      # a Krylov solve that did not converge
            reset = self.linear_solver == "direct"  # (PCReset of a field split after a
            if reset:                                # failed solve crashes in PETSc 3.25's
                snes.getKSP().getPC().reset()        # VecDestroy)
        if reset:  # the next solve's new factor reads its options (mat_mumps_icntl_14) from
            self._options.reinstate(AFTER_FAILED_FACTOR)  # the database: without them a
        else:  # factorization that needs them failed on every later solve
            self._options.release(self.comm)
        if signum := interrupt.signalled(self.comm):  # its residual ended the solve: raise
            raise interrupt.Interrupted(signum)       # it here, outside PETSc
        norm = float(snes.getFunctionNorm())
        if reason == PETSc.SNES.ConvergedReason.CONVERGED_SNORM_RELATIVE and stalled(snes, norm):
            reason = PETSc.SNES.ConvergedReason.DIVERGED_LINE_SEARCH
        return (int(reason), int(snes.getIterationNumber()),
                int(snes.getLinearSolveIterations()), norm)

    def integral(self, expr) -> float:
        """The integral of a UFL expression over the pad, the same on every rank."""
        return self.integral_form(dolfinx.fem.form(expr))

    def integral_form(self, form) -> float:
        """The value of a compiled scalar form, summed over the ranks."""
        return self.comm.allreduce(dolfinx.fem.assemble_scalar(form), op=MPI.SUM)

    def drain_outflow_rate(self) -> float:
        """Volume flow out through the drains from the consistent (reaction) flux, m^3/s.

        The film rows assembled without boundary conditions, summed over the drain dofs: the
        rows of all other dofs vanish at convergence, so the sum is the scheme's own flux.
        """
        vec = self._film_vec
        with vec.localForm() as loc:
            loc.set(0.0)
        dolfinx.fem.petsc.assemble_vector(vec, self.problem.F[0])
        vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        local = float(np.sum(vec.array_r[self._owned_drains]))
        total = self.comm.allreduce(local, op=MPI.SUM)
        if self.t.value == 0.0:
            return 0.0
        return -total * self.block_area * self.u_s.value / (self.t.value
                                                             * self._film_row_step())

    def pressure_field(self):
        """p as a dolfinx Function, Pa (a new Function)."""
        V = self.P.function_space
        p = dolfinx.fem.Function(V, name="pressure")
        p.x.array[:] = self.p0 * self.P.x.array
        return p

    def centre_line(self, n: int = 201):
        """Points along x through the middle of the pad's bounding box, (n, 3) array, m."""
        x = self.pad.mesh.geometry.x
        lo = [self.comm.allreduce(float(x[:, i].min()), op=MPI.MIN) for i in range(2)]
        hi = [self.comm.allreduce(float(x[:, i].max()), op=MPI.MAX) for i in range(2)]
        pts = np.zeros((n, 3))
        span = hi[0] - lo[0]
        pts[:, 0] = np.linspace(lo[0] + 1e-9 * span, hi[0] - 1e-9 * span, n)
        pts[:, 1] = 0.5 * (lo[1] + hi[1])
        return pts

    def sample_function(self, function, points: np.ndarray) -> np.ndarray | None:
        """A scalar Function at ``points`` (rank 0 gets the array; other ranks None). NaN
        off the mesh."""
        mesh = self.pad.mesh
        key = points.tobytes()
        probes = self.__dict__.setdefault("_probes", {})
        if key not in probes:
            from dolfinx import geometry as g

            tree = g.bb_tree(mesh, mesh.topology.dim)
            cand = g.compute_collisions_points(tree, points)
            hits = g.compute_colliding_cells(mesh, cand, points)
            idx, cells = [], []
            for i in range(len(points)):
                links = hits.links(i)
                if len(links):
                    idx.append(i)
                    cells.append(links[0])
            probes[key] = (np.array(idx, dtype=np.int64), np.array(cells, dtype=np.int32))
        idx, cells = probes[key]
        vals = (function.eval(points[idx], cells).ravel() if len(idx)
                else np.zeros(0))
        gathered = self.comm.gather((idx, vals), root=0)
        if self.comm.rank != 0:
            return None
        out = np.full(len(points), np.nan)
        for i, v in gathered:
            out[i] = v
        return out


def stalled(snes, norm: float) -> bool:
    """Whether a solve that PETSc ended as ``CONVERGED_SNORM_RELATIVE`` (the step below
    ``snes_stol ||x||``) stalled short of a solution, at the final residual ``norm``.

    newtonls reports that reason also when its line search *failed* at the first iteration
    with such a step, at any residual (PETSc 3.25, src/snes/impls/ls/ls.c): a Newton
    direction that did not lower the residual ended a solve at its initial guess as
    converged, and the time loop accepted the guess (the sliding mud of
    ``tests/test_rheology_sliding_slot.py``: 0 iterations at ||F|| = 2.6e-3 and 3.9e-2, the
    film and force rows unsolved). A step that vanishes after accepted Newton steps is a
    convergence to round-off (a warm-started solve ends so at 1e-10: tests/test_tilt.py), so
    only a solve with no accepted step, above ``snes_atol``, stalled."""
    _, atol, _, _ = snes.getTolerances()
    return snes.getIterationNumber() == 0 and not norm <= atol


def linear_choice(choice: str, cavitating: bool) -> str:
    """``numerics.linear_solver`` of a block model: a cavitating film's complementarity rows
    leave the film block without a diagonal, so ``auto`` is direct there and ``iterative``
    is refused (treadsim/problem.py refuses it in a scene)."""
    if not cavitating:
        return choice
    if choice == "iterative":
        raise ValueError("the iterative transient solver does not take mass-conserving "
                         "cavitation")
    return "direct"


def streamwise_size(mesh):
    """Each cell's extent along x (m), a DG0 field: the upwinding length of theta."""
    Q = dolfinx.fem.functionspace(mesh, ("DG", 0))
    size = dolfinx.fem.Function(Q, name="streamwise_size")
    x = mesh.geometry.x[mesh.geometry.dofmaps[0], 0]
    n = mesh.topology.index_map(mesh.topology.dim).size_local
    size.x.array[Q.dofmap.list[:n].ravel()] = (x.max(axis=1) - x.min(axis=1))[:n]
    size.x.scatter_forward()
    return size
