"""The reduced rigid-block method: a table of the pad's flow resistance and an ODE in u.

For a rigid block the separation ``u(t)`` is one number, so the film equation at any instant is
linear in ``p``: ``-div(k_u grad p) = -du/dt`` with ``k_u = h^3 phi_p(h) / (12 eta)``,
``h = u + d(x)``. Hence ``p = -(du/dt) psi_u`` where ``-div(k_u grad psi_u) = 1``, ``psi_u = 0``
on the drains, and the force balance ``int p dA + A_blocks p_cont(u) = F_N`` gives the ODE

    du/dt = -(F_N - A_blocks p_cont(u)) / int psi_u dA.

Scaling ``k_u`` by the blocks' conductance ``k_b(u) = u^3 phi_p(u) / (12 eta)`` leaves the
resistance ``G(u) = k_b(u) int psi_u dA`` (m^4), which depends on the geometry alone (the
flow factor of the mean separation is common to the whole film, as in docs/design.md s. 2), not on
``eta``, the load or the roughness, so one table serves every fluid, load and surface. With no
resolved channel ``G`` is a constant (one Poisson solve). With resolved channels ``G(u)`` is
tabulated at log-spaced separations and interpolated monotonically in log-log.
"""

from __future__ import annotations

import math
import time

import numpy as np

from dataclasses import dataclass

from treadsim import interrupt
from treadsim.errors import SolverError
from treadsim.physics.closures import equilibrium_separation
from treadsim.fem import MPI, dolfinx
from treadsim.physics.film import (conductance, conductance_ratio, drain_condition,
                                   sliding_speed)

from .blocks import SLIDING_COLUMNS, Level, sliding_row
from .options import SolverOptions, linear_defaults

WARM_STARTS = 8
"""Solutions an iterative table keeps to start later separations from (the nearest in ln u)."""


class ResistanceTable:
    """``G(u) = k_b(u) int psi_u dA`` (m^4) and ``B(u)`` = its part over the blocks (m^4).

    Args:
        pad: the meshed pad (``treadsim.geometry.pad.PadMesh``).
        degree: Lagrange degree of ``psi``.
        scene_options: the scene's ``numerics.petsc_options`` (over MUMPS LU).
        command_line: PETSc words of the command line.
        homogenized: a ``solvers.homogenize.HomogenizedLevel`` whose effective conductance
            tensor replaces the blocks' (None: no homogenized level).
        linear_solver: ``numerics.linear_solver``: auto, direct (MUMPS LU) or iterative
            (CG + GAMG, warm-started from the nearest solved separation).
        tolerance: ``numerics.table_tolerance``, which sets the iterative solves' ``ksp_rtol``
            (``solvers.options.KSP_SHARE``).
    """

    def __init__(self, pad, degree: int = 1, scene_options: dict | None = None,
                 command_line: list[str] = (), homogenized=None, linear_solver: str = "auto",
                 tolerance: float = 1e-3):
        import ufl

        from treadsim.fem import PETSc

        self.pad, self.homogenized = pad, homogenized
        mesh = pad.mesh
        tdim = mesh.topology.dim
        self.V = dolfinx.fem.functionspace(mesh, ("Lagrange", degree))
        Q = dolfinx.fem.functionspace(mesh, ("DG", 0))
        self.k_xx = dolfinx.fem.Function(Q)  # K_xx / k_b(u) per cell: each tag's part
        self.k_yy = dolfinx.fem.Function(Q)  # K_yy / k_b(u) per cell   (_assemble_parts)
        ncells = mesh.topology.index_map(tdim).size_local + mesh.topology.index_map(tdim).num_ghosts
        depth = np.zeros(ncells)
        for tag, d in pad.depth.items():
            depth[pad.cell_tags.find(tag)] = d
        self.resolved = mesh.comm.allreduce(bool(np.any(depth > 0)), op=MPI.LOR) or \
            homogenized is not None
        """Whether G depends on u (resolved channels or a homogenized level)."""
        bc, _ = drain_condition(pad, self.V)
        psi, v = ufl.TrialFunction(self.V), ufl.TestFunction(self.V)
        dx = ufl.Measure("dx", domain=mesh, subdomain_data=pad.cell_tags)
        self.linear_solver, defaults = linear_defaults(linear_solver, self.dofs(), tolerance)
        """``direct`` or ``iterative``: what ``numerics.linear_solver`` chose."""
        self._options = SolverOptions("resistance", defaults, scene_options, command_line)
        self._problem = dolfinx.fem.petsc.LinearProblem(
            (self.k_xx * psi.dx(0) * v.dx(0) + self.k_yy * psi.dx(1) * v.dx(1)) * dx, v * dx,
            bcs=[bc], petsc_options_prefix=self._options.prefix)
        self._problem.solver.setFromOptions()
        self._warm = self._problem.solver.getInitialGuessNonzero()
        self._kept: dict = {}  # u -> local solution, the warm starts of an iterative table
        self._parts = None  # (cell tag, direction) -> matrix: ``_assemble_parts``
        self.psi = self._problem.u
        """``k_b(u) psi_u`` of the last ``solve`` (m^2): the pressure is ``-(du/dt) psi / k_b``."""
        # int psi dA and its part over the blocks as dot products with the solution (psi = 0
        # on the drains, where the right-hand side is zeroed): one assembly, not one a solve
        self._blocks = dolfinx.fem.petsc.assemble_vector(
            dolfinx.fem.form(v * dx(pad.groups.get("blocks"))))
        self._blocks.ghostUpdate(PETSc.InsertMode.ADD, PETSc.ScatterMode.REVERSE)
        self.solves = 0
        self.solve_time = 0.0
        self.ksp_iterations = 0
        self._checked, self._checked_tolerance = set(), None
        self.u_table = np.zeros(0)
        self.G_table = np.zeros(0)
        self.B_table = np.zeros(0)

    def dofs(self) -> int:
        return self.V.dofmap.index_map.size_global * self.V.dofmap.index_map_bs

    def close(self) -> None:
        """Destroy the resistance solver, its matrix and vectors and the assembled parts
        (collective: a MUMPS factor)."""
        p = self._problem
        for obj in (p.solver, p.A, p.b, p.x, self._blocks, *(self._parts or {}).values()):
            obj.destroy()

    def solve(self, u: float) -> tuple[float, float]:
        """``(G(u), B(u))`` by one linear solve, m^4 (``Interrupted`` before it when the run
        was signalled: ``treadsim.interrupt``)."""
        interrupt.check(self.pad.mesh.comm)
        t0 = time.perf_counter()
        self._solve_linear(u)
        self._options.release(self.pad.mesh.comm)
        ksp = self._problem.solver
        if ksp.getConvergedReason() <= 0:
            raise SolverError(f"resistance solve failed at u = {u:g} m "
                               f"(KSP reason {ksp.getConvergedReason()})")
        self.ksp_iterations += ksp.getIterationNumber()
        total, blocks = self._problem.b.dot(self._problem.x), self._blocks.dot(self._problem.x)
        if self.homogenized is not None:  # each sub-block drains into its channels first
            h = self.homogenized
            local = h.local_mean_psi * (1.0 - h.fraction) * self.pad.block_area
            total, blocks = total + local, blocks + local
        self.solves += 1
        self.solve_time += time.perf_counter() - t0
        if self._warm:
            self._kept[u] = (float(total), self._problem.x.array.copy())
            if len(self._kept) > WARM_STARTS:  # drop the oldest
                del self._kept[next(iter(self._kept))]
        return float(total), float(blocks)

    def _assemble_parts(self) -> None:
        """The right-hand side (the unit source), and the matrix of each cell tag's conductance
        (1 on its cells, per direction when a homogenized level makes it anisotropic), all in
        the one sparsity pattern, with the drains' identity rows apart: the matrix at any u is
        then their combination (``_solve_linear``), not an assembly."""
        from treadsim.fem import PETSc

        p, petsc = self._problem, dolfinx.fem.petsc
        with p.b.localForm() as local:
            local.set(0.0)
        petsc.assemble_vector(p.b, p.L)
        petsc.apply_lifting(p.b, [p.a], bcs=[p.bcs])
        p.b.ghostUpdate(PETSc.InsertMode.ADD, PETSc.ScatterMode.REVERSE)
        petsc.set_bc(p.b, p.bcs)
        axes = ("xx", "yy") if self.homogenized is not None else ("xx+yy",)
        self._parts = {}
        for tag in sorted(self.pad.depth):
            cells = self.pad.cell_tags.find(tag)
            for axis in axes:
                self.k_xx.x.array[:], self.k_yy.x.array[:] = 0.0, 0.0
                for k, name in ((self.k_xx, "xx"), (self.k_yy, "yy")):
                    if name in axis:
                        k.x.array[cells] = 1.0
                self._parts[tag, axis] = self._assembled(diagonal=0.0)
        self.k_xx.x.array[:], self.k_yy.x.array[:] = 0.0, 0.0
        self._drains = self._assembled(diagonal=1.0)
        p.A.zeroEntries()
        dolfinx.fem.petsc.assemble_matrix(p.A, p.a, bcs=p.bcs)  # the operator, assembled once
        p.A.assemble()

    def _assembled(self, diagonal: float):
        """The form's matrix at the current ``k_xx``, ``k_yy``, with ``diagonal`` on the drain
        rows and columns."""
        p = self._problem
        A = dolfinx.fem.petsc.create_matrix(p.a)
        dolfinx.fem.petsc.assemble_matrix(A, p.a, bcs=p.bcs, diag=diagonal)
        A.assemble()
        return A

    def _solve_linear(self, u: float) -> None:
        """The matrix at ``u`` as the tags' matrices times their conductance ratios (the same
        sparsity pattern every time), then the solve."""
        from treadsim.fem import PETSc

        p, petsc = self._problem, dolfinx.fem.petsc
        if self._parts is None:
            self._assemble_parts()
        same = PETSc.Mat.Structure.SAME_NONZERO_PATTERN
        fine = self.homogenized.conductance(u) if self.homogenized is not None else None
        block = self.pad.groups["blocks"]
        p.A.zeroEntries()
        p.A.axpy(1.0, self._drains, same)
        for (tag, axis), part in self._parts.items():
            # phi_p(u) is common to the whole film (docs/design.md s. 2)
            c = float(conductance_ratio(u, self.pad.depth[tag]))
            if fine is not None and tag == block:
                c *= fine[0] if axis == "xx" else fine[1]
            p.A.axpy(c, part, same)
        if self._warm:
            self._start_from_nearest(u)
        p.solver.solve(p.b, p.x)
        p.x.ghostUpdate(PETSc.InsertMode.INSERT, PETSc.ScatterMode.FORWARD)
        petsc.assign(p.x, p.u)

    def _start_from_nearest(self, u: float) -> None:
        """Initial guess of an iterative solve: the kept solution nearest in ln u, scaled by
        the table's G(u) / G(nearest) once it has two points, when its residual is below
        that of a zero guess (far separations differ by decades in the channels)."""
        x = self._problem.x
        x.set(0.0)
        if not self._kept:
            return
        near = min(self._kept, key=lambda k: abs(math.log(k / u)))
        g_near, kept = self._kept[near]
        scale = 1.0
        if len(self.u_table) >= 2 and self.resolved:
            scale = float(self(np.clip(u, self.u_table[0], self.u_table[-1]))[0]) / g_near
        x.array[:] = scale * kept
        A, b = self._problem.A, self._problem.b
        r = b.duplicate()
        A.mult(x, r)
        r.aypx(-1.0, b)  # b - A x
        if r.norm() >= b.norm():
            x.set(0.0)
        r.destroy()

    def build(self, u_low: float, u_high: float, tolerance: float, max_points: int) -> None:
        """Tabulate G over [u_low, u_high] (m) until log-log monotone interpolation is within
        ``tolerance`` (relative) at the log-midpoint of every interval, or ``max_points``
        separations are solved; a pad without resolved channels or homogenized levels needs
        one solve, since G is then independent of u. A later call over a wider range (the ODE
        passing the table's lower end) solves only the new part: the intervals already
        checked stay checked."""
        if not self.resolved:
            g, b = self.solve(u_high)
            self.u_table, self.G_table, self.B_table = np.array([u_high]), np.array([g]), \
                np.array([b])
            return
        known = {u: (g, b) for u, g, b in zip(self.u_table, self.G_table, self.B_table)
                 if u_low <= u <= u_high}
        if self._checked_tolerance != tolerance:
            self._checked, self._checked_tolerance = set(), tolerance
        checked = self._checked  # intervals (lower end) whose midpoint was within tolerance
        spans = [(u_low, u_high)] if not known else \
            [(a, b) for a, b in ((u_low, min(known)), (max(known), u_high)) if a < b]
        for a, b in spans:  # 5 points over each part of the range not tabulated yet
            for u in np.geomspace(a, b, 5):
                if u not in known:
                    known[u] = self.solve(u)
        while True:
            self._set(known)
            us = self.u_table
            todo = [(a, b) for a, b in zip(us[:-1], us[1:]) if a not in checked]
            if not todo or len(known) >= max_points:
                return
            for a, b in todo:
                mid = math.sqrt(a * b)
                predicted = float(self(mid)[0])
                known[mid] = self.solve(mid)
                if abs(predicted / known[mid][0] - 1.0) <= tolerance:
                    checked.update((a, mid))
                if len(known) >= max_points:
                    break

    def _set(self, known: dict) -> None:
        from scipy.interpolate import PchipInterpolator

        us = np.array(sorted(known))
        self.u_table = us
        self.G_table = np.array([known[u][0] for u in us])
        self.B_table = np.array([known[u][1] for u in us])
        self._logG = PchipInterpolator(np.log(us), np.log(self.G_table))
        self._logB = PchipInterpolator(np.log(us), np.log(self.B_table))

    def __call__(self, u):
        """``(G(u), B(u))`` from the table, m^4 (u inside the tabulated range)."""
        if not self.resolved:
            return self.G_table[0] + 0 * np.asarray(u), self.B_table[0] + 0 * np.asarray(u)
        x = np.log(np.asarray(u, dtype=float))
        return np.exp(self._logG(x)), np.exp(self._logB(x))

    def check(self, samples: int = 3) -> float:
        """Largest relative error of the interpolated G at midpoints between table entries,
        against direct solves (0 for a constant G)."""
        if not self.resolved or len(self.u_table) < 2:
            return 0.0
        mids = np.sqrt(self.u_table[:-1] * self.u_table[1:])
        picks = mids[np.linspace(0, len(mids) - 1, samples).round().astype(int)]
        errs = [abs(self(u)[0] / self.solve(u)[0] - 1.0) for u in picks]
        return float(max(errs))


LINEAR_BAND = 1e-6
"""|u - u_eq| / u_eq below which the force balance is taken as linear in u - u_eq."""

GAUSS_POINTS = 8
"""Gauss-Legendre points per interval of the time quadrature."""

NEWTON_ITERATIONS = 8
"""Newton iterations for the separation at each sample time (quadratic from a linear guess)."""


def integrate(table: ResistanceTable, closures, *, nominal_pressure: float, block_area: float,
              viscosity: float, initial_separation: float, start: float, end: float,
              rtol: float, table_tolerance: float, table_points: int,
              samples_per_decade: int = 20, extra_times=()) -> dict:
    """Solve ``du/dt = f(u) = -(F_N - A_b sigma(u)) u^3 phi_p(u) / (12 eta G(u))`` from u(0),
    ``sigma = p_cont + Pi`` the film's normal stress (``Closures.normal_stress``).

    The load is constant, so the ODE is autonomous and separable: the time to reach ``u`` is
    the integral ``t(u) = int_u^u0 du' / (-f(u'))``. It is computed by Gauss-Legendre
    quadrature between nodes uniform (at most ``0.1 rtol^(1/4)`` apart) in
    ``w = ln|u - u_eq|`` (``ln u`` without a contact law), finer at the start so that the first
    node comes before ``start`` (or 1000 ulp of w after u0, for a film that barely conducts); ``u`` at each sample time solves ``t(u) = time`` by Newton's
    method on the same quadrature. Every interval's time is a sum of positive terms, so u never
    turns back: it falls to u_eq under a squeeze (fluid pressure >= 0) and rises to it in an
    opening film. Within
    ``LINEAR_BAND`` of u_eq the force balance is linear in ``u - u_eq`` and ``u - u_eq`` decays
    exponentially, in closed form. The resistance table is extended downwards when ``u``
    passes its lower end.

    Returns:
        dict of numpy arrays ``time_s``, ``separation_m``, ``rate_m_per_s`` (sampled
        ``samples_per_decade`` per decade, plus ``extra_times``) and ``steps``, the number of
        quadrature nodes.
    """
    load = nominal_pressure * block_area
    stress, phi = closures.normal_stress, closures.flow_factor
    u_eq = equilibrium_separation(stress, nominal_pressure) if closures.has_normal_stress() \
        else None
    u0 = initial_separation
    opening = u_eq is not None and u_eq > u0
    u_high = 1.05 * (u_eq if opening else u0)
    u_low = (0.999 * u0) if opening else (0.98 * u_eq if u_eq is not None else u0 * 1e-3)
    table.build(u_low, u_high, table_tolerance, table_points)
    # u = centre + side exp(w): the distance to equilibrium (to 0 without a contact law)
    centre, side = (0.0, 1.0) if u_eq is None else (u_eq, -1.0 if opening else 1.0)

    def rate(u):
        u = np.asarray(u, dtype=float)
        g, _ = table(np.maximum(u, table.u_table[0]))
        return -(load - block_area * stress(u)) * conductance(u, phi(u), viscosity) / g

    band = LINEAR_BAND * u_eq if u_eq is not None else 0.0
    w_band = math.log(band) if band else -math.inf
    # -dw/dt (1/s) inside the linear band, where |u - u_eq| ~ exp(-decay t)
    decay = -side * float(rate(centre + side * band)) / band if band else 0.0

    def speed(w):
        """-dw/dt (1/s) at w."""
        d = np.exp(w)
        return np.where(w <= w_band, decay,
                        -side * rate(centre + side * d) / np.maximum(d, 1e-300))

    w0 = math.log(side * (u0 - centre)) if u0 != centre else -math.inf
    step = min(0.05, 0.1 * rtol**0.25)
    ws, ts = [w0], [0.0]
    sealed = False
    xg, wg = np.polynomial.legendre.leggauss(GAUSS_POINTS)
    # the first interval ends before ``start``, but is at least 1000 ulp of w wide: a film
    # that barely conducts (an opening film near percolation) otherwise gets a zero-width
    # interval, dt = 0, and is taken as sealed
    width = (min(max(0.5 * start * float(speed(w0)), 1e3 * math.ulp(abs(w0))), step)
             if w0 > w_band else 0.0)
    while ws[-1] > w_band and ts[-1] < end and not sealed:
        widths = np.minimum(width * 1.2 ** np.arange(1, 257), step)
        width = widths[-1]
        b = np.maximum(ws[-1] - np.cumsum(widths), w_band)
        b = b[: np.searchsorted(-b, -w_band) + 1]  # up to the band, not beyond
        a = np.concatenate([[ws[-1]], b[:-1]])
        while table.resolved and centre + side * math.exp(b[-1]) < table.u_table[0]:
            table.build(table.u_table[0] * 1e-2, u_high, table_tolerance,
                        table_points + len(table.u_table))
        mid, half = 0.5 * (a + b), 0.5 * (a - b)
        inv = 1.0 / speed(mid[:, None] + half[:, None] * xg[None, :])
        dt = half * (inv * wg).sum(axis=1)
        finite = np.isfinite(dt) & (dt > 0)
        if not finite.all():  # the film stops conducting (phi_p = 0): u stays where it is
            sealed = True
            b, dt = b[: np.argmin(finite)], dt[: np.argmin(finite)]
        t_new = ts[-1] + np.cumsum(dt)
        keep = np.searchsorted(t_new, end) + 1  # the first node past the end closes the run
        ws += list(b[:keep])
        ts += list(t_new[:keep])
    ws, ts = np.array(ws), np.array(ts)
    n = max(int(samples_per_decade * math.log10(end / start)), 2)
    times = np.unique(np.concatenate([np.geomspace(start, end, n), np.asarray(extra_times, float),
                                      [start, end]]))
    times = times[(times >= start) & (times <= end)]
    w = np.full(times.shape, ws[-1])
    inside = np.flatnonzero(times <= ts[-1]) if len(ts) > 1 else np.zeros(0, dtype=int)
    i = np.searchsorted(ts, times[inside]) - 1  # the interval [node i, node i + 1] of each
    hi, lo, tau = ws[i], ws[i + 1], times[inside]
    x = hi + (lo - hi) * (tau - ts[i]) / (ts[i + 1] - ts[i])
    for _ in range(NEWTON_ITERATIONS):  # t(x) = tau by Newton on the quadrature, dt/dw = -1/speed
        half, mid = 0.5 * (hi - x), 0.5 * (hi + x)
        t_x = ts[i] + half * (wg / speed(mid[:, None] + half[:, None] * xg[None, :])).sum(axis=1)
        x = np.clip(x + (t_x - tau) * speed(x), lo, hi)
    w[inside] = x
    if ws[-1] <= w_band:  # the linear band: exponential approach, in closed form
        late = times > ts[-1]
        w[late] = ws[-1] - decay * (times[late] - ts[-1])
    d = np.exp(w)
    u = centre + side * d
    return {"time_s": times, "separation_m": u, "rate_m_per_s": -side * d * speed(w),
            "steps": len(ws)}


@dataclass
class ReducedLevel(Level):
    """A sample of the reduced solution; ``rate`` is du/dt there, m/s."""

    rate: float = 0.0


class ReducedFilm:
    """The reduced rigid method as the run driver sees it: the resistance table of the pad,
    the ODE in u, the rows of its samples and the pressure at output times.

    Args:
        pad: the meshed pad.  closures: the scene's closures.
        viscosity: eta, Pa s.  nominal_pressure: p0, Pa.  degree: Lagrange degree of psi.
        scene_options, command_line: PETSc options of the resistance solves.
        homogenized: a ``homogenize.HomogenizedLevel`` or None.
        sliding: ``(velocity m/s, start s, contact_coefficient)`` of a flat block sliding on
            a uniform film (the sliding effect ``uniform``: u(t) is that of standing still,
            the film adds the Couette drag ``eta U A / u``); None: standing.
        linear_solver, table_tolerance: ``numerics.linear_solver`` and
            ``numerics.table_tolerance`` of the resistance table.
    """

    columns = ()
    snapshot_name = "pressure"
    profile = None
    line_samples = None

    def __init__(self, pad, closures, viscosity: float, nominal_pressure: float, degree: int,
                 scene_options: dict | None = None, command_line: list[str] = (),
                 homogenized=None, sliding=None, linear_solver: str = "auto",
                 table_tolerance: float = 1e-3):
        import ufl

        self.sliding = sliding
        if sliding is not None:
            self.columns = SLIDING_COLUMNS

        self.pad, self.closures, self.fine = pad, closures, homogenized
        self.eta, self.p0 = float(viscosity), float(nominal_pressure)
        self.comm = comm = pad.mesh.comm
        self.table = ResistanceTable(pad, degree, scene_options, command_line, homogenized,
                                     linear_solver, table_tolerance)
        fine = homogenized
        # a homogenized level's channels are cut out of the blocks' contact area, add volume
        self.contact_area = pad.block_area * (1.0 - fine.fraction) if fine else pad.block_area
        fine_volume = pad.block_area * fine.fraction * fine.depth if fine else 0.0
        dx = ufl.Measure("dx", domain=pad.mesh, subdomain_data=pad.cell_tags)
        integral = lambda expr: comm.allreduce(  # noqa: E731
            dolfinx.fem.assemble_scalar(dolfinx.fem.form(expr)), op=MPI.SUM)
        self.area = integral(dolfinx.fem.Constant(pad.mesh, 1.0) * dx)
        self.depth_volume = sum(integral(dolfinx.fem.Constant(pad.mesh, float(d)) * dx(tag))
                                for tag, d in pad.depth.items() if d > 0)
        self.fine_volume = fine_volume
        self._pressure = dolfinx.fem.Function(self.table.V, name="pressure")

    @property
    def dofs(self) -> int:
        return self.table.dofs()

    def fluid_volume(self, u: float) -> float:
        """Fluid in the film, the resolved channels and a homogenized level's, m^3."""
        return u * self.area + self.depth_volume + self.fine_volume

    def integrate(self, u0: float, start: float, end: float, rtol: float,
                  table_tolerance: float, table_points: int, outputs,
                  samples=()) -> tuple[list, int]:
        """The ODE from ``u0`` (m) at t = 0: its samples as ``ReducedLevel`` (the outflow is
        the volume lost, the ODE being the volume balance itself) and the ODE's step count.
        ``outputs``: snapshot times (s); ``samples``: more sample times (s), no snapshot."""
        res = integrate(self.table, self.closures, nominal_pressure=self.p0,
                        block_area=self.contact_area, viscosity=self.eta,
                        initial_separation=u0, start=start, end=end, rtol=rtol,
                        table_tolerance=table_tolerance, table_points=table_points,
                        extra_times=[*outputs, *samples])
        v0 = self.fluid_volume(u0)
        levels = [ReducedLevel(float(t), float(u), -self.area * rate, v0 - self.fluid_volume(u),
                               t in outputs, 0, rate)
                  for t, u, rate in zip(res["time_s"], res["separation_m"],
                                        res["rate_m_per_s"])]
        return levels, int(res["steps"])

    def _block_conductance(self, u: float) -> float:
        return conductance(u, float(self.closures.flow_factor(np.array([u]))[0]), self.eta)

    def row(self, level: ReducedLevel) -> dict:
        """Block means of a sample: the fluid pressure is ``-(du/dt) psi_u`` averaged."""
        u, cl = level.u, self.closures
        pc = float(cl.contact_pressure(np.array([u]))[0])
        area = cl.contact_area_ratio(np.array([u]))
        p = -level.rate * float(self.table(u)[1]) / (self._block_conductance(u)
                                                     * self.pad.block_area)
        row = {"separation_m": u,
               "contact_area_ratio": float(area[0]) if area is not None else None,
               "contact_pressure_pa": pc, "fluid_pressure_pa": p,
               "fluid_volume_m3": self.fluid_volume(u)}
        if self.sliding is not None:
            velocity, start, _ = self.sliding
            contact_load = self.contact_area * pc
            film_load = self.contact_area * (float(cl.normal_stress(np.array([u]))[0]) - pc)
            drag = self.eta * sliding_speed(level.t, velocity, start) * self.area / u
            psi_max = self.comm.allreduce(float(np.max(self.table.psi.x.array, initial=0.0)),
                                          op=MPI.MAX)
            row |= sliding_row(self.sliding, level.t, contact_load,
                               self.p0 * self.pad.block_area - contact_load - film_load, drag,
                               (0.0, -level.rate * psi_max / self._block_conductance(u)),
                               disjoining_load=film_load)
        return row

    def field_spaces(self) -> dict:
        return {"pressure": self.table.V}

    def fields(self, level: ReducedLevel) -> dict:
        """The pressure ``-(du/dt) psi_u`` at a sample (one resistance solve when psi
        depends on u, else the table's one solve holds)."""
        if self.table.resolved:
            self.table.solve(level.u)
        self._pressure.x.array[:] = -level.rate / self._block_conductance(level.u) \
            * self.table.psi.x.array
        return {"pressure": self._pressure}

    def facts(self) -> dict:
        """The reduced run's numbers for summary.json (``reduced``)."""
        t = self.table
        return {"reduced": {"table_points": len(t.u_table), "resistance_solves": t.solves,
                            "linear_solver": t.linear_solver,
                            "ksp_iterations": t.ksp_iterations,
                            "resistance_solve_s": t.solve_time}}

    def close(self) -> None:
        self.table.close()

    def structure_numbers(self) -> dict:
        return {}

    def given_options(self) -> dict | None:
        """The resistance table's PETSc options."""
        return self.table._options.given

    def body_field_spaces(self) -> dict:
        return {}
