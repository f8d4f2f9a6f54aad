"""The rigid-block film system: pressure field p and block separation u in one SNES solve.

The film rows of ``treadsim/physics/film.py`` (docs/design.md s. 2) on the pad, with the block rigid
(``dh/dt = du/dt``), and the force balance:

    du/dt + div q = 0,  q = the film's flux terms (Poiseuille: -k(h) grad p; Couette under
    sliding: (U/2) h e_x),  h = u + h_s(x) + d(x),
    p = 0 on the drains,  int_Omega p dA + A_blocks p_cont(u) = p0 A_blocks  (force control),
    or u = the held separation  (gap control, the normal force an output).

A free tilt (``free_tilt`` given; docs/sliding.md) makes the plate's rotation about y a second
real unknown, the tilt rise ``rho`` (gap at the x- end of the plate minus gap at its x+ end
from the rotation, m): ``h = u + h_s(x) + rho (x_p - x) / L_p + d(x)`` with ``x_p`` the pivot
and ``L_p`` the plate's length, so ``u`` is the plate's separation at the pivot. Its row is
the moment balance about the pivot, which sits on the plate ``T`` (the lever arm,
``rubber.thickness``) above the film:

    int (x_p - x) (p + p_cont) dA = T F_x,   F_x = mu_c int p_cont dA + D  (while sliding),

``D`` the film's drag (the block's whole horizontal fluid force). The contact pressure is
then local, ``p_cont(u + h_s + rho (x_p - x)/L_p)`` per vertex of the blocks (lumped), so that
the asperities under a lowered edge carry its moment.

Mass-conserving cavitation (``cavitation_pressure`` given; JFO / Elrod-Adams, docs/sliding.md)
is the part ``cavitation.Cavitation``: the fluid fraction theta, a second P1 field in the same
SNES, the film rows storing ``d(theta h)/dt`` (lumped), the Couette flux carrying ``theta h``
(upwinded), and one row ``min(pi, 1 - theta)`` per vertex; its first solve starts from the
full film (``_cold_start``).

Time is log time ``tau = ln t``; the caller gives the BDF weights of ``du/dtau`` for the step.
Unknowns are scaled: ``P = p / p0`` (Lagrange P1/P2) and ``U = u / u_s`` (a real space, one
global dof), with ``u_s`` the separation at the start of the step. The film rows are
multiplied by ``t / (u_s A_blocks)`` and the force row divided by ``F_N``, so every residual
entry is dimensionless; the film rows are also multiplied by ``1 / a0`` (about the step), so
they are a relative change of u over the step and round-off does not grow as steps shrink. The closures
enter through their value and derivative at the current Newton iterate (exact Jacobian).
This module does not step in time (``integrate`` does, through the ``blocks.BlockModel``
methods).
"""

from __future__ import annotations

import numpy as np

from treadsim.fem import MPI, PETSc, dolfinx  # noqa: F401 - import order (treadsim.fem)

import basix.ufl  # noqa: E402
import ufl  # noqa: E402

from treadsim.physics.film import (LUMPED, channel_depth, drag_stress,  # noqa: E402
                                   flux_terms, normal_stress, sliding_speed, storage,
                                   transport)
from treadsim.physics.friction import friction  # noqa: E402
from treadsim.physics.rheology import FlowLaw, Newtonian  # noqa: E402
from treadsim.physics.shape import shape_height_ufl  # noqa: E402

from .blocks import (CAVITATION_MAX_IT, SLIDING_COLUMNS, SLOT_OPTIONS,  # noqa: E402
                     FilmBlock, SolveResult, linear_choice, sliding_row)
from .cavitation import Cavitation  # noqa: E402

START_FRACTION = 0.9
"""theta of the cold start where the full film's p falls below p_cav."""
TILT_COLUMNS = ("tilt_rad", "smallest_gap_m")
"""timeseries.csv columns of a free tilt: the plate's rotation about y (rad, positive when
the x- end rises) and the smallest film gap u + h_s + rho (x_p - x)/L_p over the pad (m)."""


_ADVICE = {
    "solve": "Newton fails even on the smallest step; check the PETSc options and look with "
             "'-- -snes_monitor -ksp_converged_reason'",
    "error": "the local error stays above numerics.time_tolerance; raise it",
    "u <= 0": "the block reaches the substrate; give the surface a contact closure "
              "(surface.model, effects.contact)",
}


class RigidFilm(FilmBlock):
    """The coupled (p, u) system of a rigid block on a meshed pad (a ``blocks.BlockModel``).

    Args:
        pad: a ``treadsim.geometry.pad.PadMesh``.
        closures: contact and flow-factor closures of u (``treadsim.physics.closures``).
        viscosity: eta, Pa s.
        nominal_pressure: p0 = F_N / A_blocks, Pa.
        degree: Lagrange degree of p (1 or 2).
        scene_options: the scene's ``numerics.petsc_options`` (over
            ``options.transient_defaults``).
        command_line: PETSc words of the command line (over the scene's).
        fluxes: the film's flux terms (``treadsim.physics.film.flux_terms``).
        geometry: the scene's geometry, for the shape ``h_s(x)`` of its blocks
            (``treadsim.physics.shape``); None: flat.
        held_separation: gap control: the plate held at this u (m); None: force control.
        sliding: ``(velocity m/s, start s, contact_coefficient)`` for the friction columns
            (``SLIDING_COLUMNS``); None: a standing block, no such columns.
        cavitation_pressure: p_cav (Pa, gauge) of mass-conserving cavitation (P1 only);
            None: a full film.
        law: the fluid's ``physics.rheology.FlowLaw`` for the drag (its flux is in
            ``fluxes``); None: Newtonian with ``viscosity``.
        free_tilt: ``(pivot x m, plate length m, lever arm m)``: the plate's rotation about y
            is free (the state is then ``[u, rho]``); None: held level (the state is u).
        linear_solver: ``numerics.linear_solver``: auto, direct (MUMPS LU) or iterative
            (FGMRES with the real dofs' Schur complement and GAMG, docs/solver.md).
    """

    def __init__(self, pad, closures, viscosity: float, nominal_pressure: float,
                 degree: int, scene_options: dict | None = None, command_line: list[str] = (),
                 fluxes=None, geometry=None, held_separation: float | None = None,
                 sliding: tuple[float, float, float] | None = None,
                 cavitation_pressure: float | None = None,
                 free_tilt: tuple[float, float, float] | None = None, law: FlowLaw | None = None,
                 linear_solver: str = "auto"):
        self.pad, self.closures = pad, closures
        self.free_tilt = free_tilt
        self.law = law or Newtonian(float(viscosity))
        if not self.law.linear:
            self.regularization = dolfinx.fem.Constant(pad.mesh, PETSc.ScalarType(1.0))
        self.eta, self.p0 = float(viscosity), float(nominal_pressure)
        mesh = pad.mesh
        self.comm = mesh.comm
        self.V = dolfinx.fem.functionspace(mesh, ("Lagrange", degree))
        self.R = dolfinx.fem.functionspace(mesh, basix.ufl.real_element(mesh.basix_cell(), ()))
        self.P = dolfinx.fem.Function(self.V, name="scaled_pressure")
        self.U = dolfinx.fem.Function(self.R, name="scaled_separation")
        self.cavitation = None
        """The ``cavitation.Cavitation`` part (mass-conserving cavitation), None: a full film."""
        spaces = [self.V, self.R]
        if free_tilt is not None:  # the tilt rise rho = u_s B: its own real space
            self.R_tilt = dolfinx.fem.functionspace(
                mesh, basix.ufl.real_element(mesh.basix_cell(), ()))
            self.B = dolfinx.fem.Function(self.R_tilt, name="scaled_tilt_rise")
            spaces.append(self.R_tilt)
        if cavitation_pressure is None:
            q, r, *tilt_test = ufl.TestFunctions(ufl.MixedFunctionSpace(*spaces))
        else:
            if degree != 1:
                raise ValueError("mass-conserving cavitation pairs nodal p and theta: P1 only")
            cav = self.cavitation = Cavitation(pad, cavitation_pressure, nominal_pressure)
            q, w, r, *tilt_test = ufl.TestFunctions(
                ufl.MixedFunctionSpace(self.V, cav.V, *spaces[1:]))

        self.depth = channel_depth(pad)
        c = lambda v=0.0: dolfinx.fem.Constant(mesh, PETSc.ScalarType(v))  # noqa: E731
        self.t, self.h, self.u_s, self.hist = c(1.0), c(1.0), c(1.0), c(-1.0)
        self.hist_tilt = c(0.0)
        self.u_star, self.phi, self.dphi, self.pc, self.dpc = c(1.0), c(1.0), c(), c(), c()

        dx = ufl.Measure("dx", domain=mesh, subdomain_data=pad.cell_tags)
        one = dolfinx.fem.Constant(mesh, PETSc.ScalarType(1.0))
        self.area = self.integral(one * dx)
        self.block_area = float(pad.block_area)
        self.depth_volume = self.integral(self.depth * dx)
        self._dx_blocks = dx(pad.groups["blocks"])

        self.shape = (0.0 if geometry is None
                      else shape_height_ufl(geometry, ufl.SpatialCoordinate(mesh)[0]))
        self.shape_volume = self.integral(self.shape * dx) if geometry is not None else 0.0
        u = self.u_s * self.U
        phi = self.phi + self.dphi * (u - self.u_star)
        pc = self.pc + self.dpc * (u - self.u_star)
        x = ufl.SpatialCoordinate(mesh)[0]
        if free_tilt is not None:
            pivot, self.plate_length, self.lever_arm = map(float, free_tilt)
            self.pivot = pivot
            self.lean = (pivot - x) / self.plate_length  # d h / d rho
            self.lean_volume = self.integral(self.lean * dx)
            self._tilt_nodes(geometry)
            u_local = u + self.shape + self.u_s * self.B * self.lean
            self.gap = u_local + self.depth
        else:
            self.gap = u + self.shape + self.depth
        cavitating = cavitation_pressure is not None
        fields = self.film_fields(phi, self.cavitation)
        fluxes = [f(fields) for f in (fluxes or flux_terms())]
        self.slot = fields.slot
        inv_ab = 1.0 / self.block_area
        # film rows: [dh/dtau + t div q] / (a0 u_s A_blocks), du/dtau / (a0 u_s) = U + hist
        transported = self.h * self.t / self.u_s * transport(fluxes, q) * inv_ab * dx
        rate = self.U + self.hist  # du/dtau / (a0 u_s); a free tilt adds drho/dtau (x_p-x)/L_p
        if free_tilt is not None:
            rate = rate + (self.B + self.hist_tilt) * self.lean
        if not cavitating:
            film = storage(rate, q) * inv_ab * dx + transported
        else:  # d(theta h)/dtau / (a0 u_s), lumped: theta h / u_s + h (sum_k c_k theta_k h_k)/u_s
            dxv = ufl.Measure("dx", domain=mesh, subdomain_data=pad.cell_tags,
                              metadata=LUMPED)
            stored = cav.stored(self.gap, self.shape + self.depth, self.u_s, 1.0, self.h)
            film = storage(stored, q) * inv_ab * dxv + transported
            # weighted like the film rows' transport (1 + t / a0), so that the SNES's norm
            # test sees both
            self._complementarity = cav.rows(self.p0 * self.P, 1.0 + self.h * self.t, w, inv_ab)
            cav.report(self.gap)
        self.held = held_separation
        if free_tilt is not None:  # local contact: p_cont at each vertex of the blocks
            dx_contact = ufl.Measure("dx", domain=mesh, subdomain_data=pad.cell_tags,
                                     metadata=LUMPED)(pad.groups["blocks"])
            pc_local = self.pc_local + self.dpc_local * (u_local - self.u_local_star)
        interface = closures.interface
        if held_separation is None and free_tilt is None:
            sigma = normal_stress(pc, u, interface)
            force = (self.P * inv_ab + (sigma / self.p0 - 1.0) / self.area) * r * dx
        elif held_separation is None:
            sigma_local = normal_stress(pc_local, u_local, interface)
            force = ((self.P * inv_ab - 1.0 / self.area) * r * dx
                     + sigma_local / self.p0 * inv_ab * r * dx_contact)
        else:  # the plate held: U = u_held / u_s
            self.u_held = c(held_separation)
            force = (self.U - self.u_held / self.u_s) / self.area * r * dx
        self.sliding = sliding
        if sliding is not None:
            velocity, start, mu_contact = sliding
            speed = sliding_speed(self.t, velocity, start)
            # drag on the substrate = the block's whole horizontal fluid force (docs/sliding.md)
            drag = drag_stress(self.law, speed, self.gap, self.p0 * self.P,
                               cav.theta if cavitating else 1.0, fields.slot)
        forms = [film] + ([self._complementarity] if cavitating else []) + [force]
        unknowns = [self.P] + ([cav.theta] if cavitating else []) + [self.U]
        if free_tilt is not None:
            # [int (x_p - x)(p + p_cont) dA - T F_x] / (F_N L_p), F_N = p0 A_blocks
            s_, arm = tilt_test[0], pivot - x
            scale = 1.0 / (self.p0 * self.block_area * self.plate_length)
            fluid_moment = arm * self.p0 * self.P
            contact_moment = arm * normal_stress(pc_local, u_local, interface)
            if sliding is not None:
                on = sliding_speed(self.t, 1.0, start)  # 1 while sliding: the friction acts
                # the drag's moment only while sliding (at rest the drag is 0, but a power
                # law's K (U/h)^n has an infinite derivative at U = 0: a NaN in this row)
                fluid_moment = fluid_moment - self.lever_arm * ufl.conditional(
                    ufl.gt(self.t, start), drag, 0.0)
                contact_moment = contact_moment - self.lever_arm * friction(on * pc_local, 0.0,
                                                                            mu_contact)
            moment = (fluid_moment * scale * s_ * dx + contact_moment * scale * s_ * dx_contact)
            forms.append(moment)
            unknowns.append(self.B)
        # the active set may change a few vertices per Newton iteration from a cold start
        options = ({"snes_max_it": CAVITATION_MAX_IT} if cavitating else {}) \
            | (SLOT_OPTIONS if self.slot is not None else {})
        self.setup_problem(forms, unknowns, self.V, "rigid", options, scene_options,
                           command_line, reals=[self.U] + ([self.B] if free_tilt else []),
                           linear_solver=linear_choice(linear_solver, cavitating))
        self._block_pressure = dolfinx.fem.form(self.P * self._dx_blocks)
        self._pad_pressure = dolfinx.fem.form(self.P * dx)
        if sliding is not None:
            self.columns = SLIDING_COLUMNS
            self.profile = ("fluid pressure p (Pa)", False)
            self._drag = dolfinx.fem.form(drag * dx)
        if free_tilt is not None:
            self.columns = self.columns + TILT_COLUMNS
        self._saved = self.P.x.array.copy()
        self._solved = False

    def _tilt_nodes(self, geometry) -> None:
        """The free tilt's nodal data on a P1 space: the local contact's value, derivative
        and linearization point (fields), and per vertex ``h_s`` and ``(x_p - x)/L_p``."""
        from treadsim.physics.shape import shape_height

        mesh = self.pad.mesh
        # theta's space when cavitating (the same vertices: its history uses these values)
        V1 = self.V1 = (self.cavitation.V if self.cavitation is not None
                        else dolfinx.fem.functionspace(mesh, ("Lagrange", 1)))
        fn = lambda name: dolfinx.fem.Function(V1, name=name)  # noqa: E731
        self.pc_local, self.dpc_local = fn("contact_pressure"), fn("contact_derivative")
        self.u_local_star = fn("local_separation")
        x = V1.tabulate_dof_coordinates()[:, 0]
        self._node_shape = (np.zeros_like(x) if geometry is None
                            else shape_height(geometry, x))
        self._node_lean = (self.pivot - x) / self.plate_length
        self._n_owned = V1.dofmap.index_map.size_local
        v = ufl.TestFunction(V1)
        blocks = ufl.Measure("dx", domain=mesh, subdomain_data=self.pad.cell_tags,
                             metadata=LUMPED)(self.pad.groups["blocks"])
        vec = dolfinx.fem.assemble_vector(dolfinx.fem.form(v * blocks))
        vec.scatter_reverse(dolfinx.la.InsertMode.add)
        self._block_mass = vec.array[: self._n_owned].copy()  # int_blocks phi_i dA, owned
        lo = self.comm.allreduce(float(x.min(initial=np.inf)), op=MPI.MIN)
        hi = self.comm.allreduce(float(x.max(initial=-np.inf)), op=MPI.MAX)
        self._edge_lean = np.array([(self.pivot - lo), (self.pivot - hi)]) / self.plate_length
        self._edge_shape = (np.zeros(2) if geometry is None
                            else shape_height(geometry, np.array([lo, hi])))

    def _parts(self, state) -> tuple[float, float]:
        """(u, rho) of a state (m): a held plate's state is u, a free tilt's ``[u, rho]``."""
        if self.free_tilt is None:
            return float(state), 0.0
        return float(state[0]), float(state[1])

    def _local_separation(self, u: float, rise: float) -> np.ndarray:
        """u + h_s + rho (x_p - x)/L_p at the P1 vertices (owned and ghost), m."""
        return u + self._node_shape + rise * self._node_lean

    def smallest_gap(self, state) -> float:
        """The smallest gap u + h_s + rho (x_p - x)/L_p over the pad's vertices, m (the same on
        every rank); u for a held plate on a flat block."""
        u, rise = self._parts(state)
        if self.free_tilt is None:
            return u
        local = self._local_separation(u, rise)[: self._n_owned]
        return self.comm.allreduce(float(local.min(initial=np.inf)), op=MPI.MIN)

    def _mean_local_contact(self, u: float, rise: float) -> tuple[float, float | None, float]:
        """Blocks' means (lumped) of p_cont (Pa), A/A0 (None without an area) and the
        disjoining pressure Pi (Pa) of the local separation of a free tilt."""
        local = self._local_separation(u, rise)[: self._n_owned]
        cl, m = self.closures, self._block_mass
        area, contact = cl.contact_area_ratio(local), cl.contact_pressure(local)
        sums = self.comm.allreduce(np.array([
            float(np.dot(m, contact)),
            float(np.dot(m, area)) if area is not None else 0.0,
            float(np.dot(m, cl.normal_stress(local) - contact))]),
            op=MPI.SUM)
        return (sums[0] / self.block_area,
                None if area is None else sums[1] / self.block_area, sums[2] / self.block_area)

    @property
    def dofs(self) -> int:
        """Global number of unknowns (pressure dofs + 1, + 1 for a free tilt)."""
        im = self.V.dofmap.index_map
        return im.size_global * self.V.dofmap.index_map_bs + 1 + (self.free_tilt is not None)

    # --- closures at the Newton iterate -----------------------------------------------------
    def _update_closures(self) -> None:
        cl = self.closures
        u = self._scaled_separation() * self.u_s.value
        a = np.array([u])
        self.u_star.value = u
        self.phi.value = float(cl.flow_factor(a)[0])
        self.dphi.value = float(cl.flow_factor_derivative(a)[0])
        self.pc.value = float(cl.contact_pressure(a)[0])
        self.dpc.value = float(cl.contact_pressure_derivative(a)[0])
        if self.free_tilt is not None:
            local = self._local_separation(u, self._scaled_tilt() * self.u_s.value)
            self.u_local_star.x.array[:] = local
            self.pc_local.x.array[:] = cl.contact_pressure(local)
            self.dpc_local.x.array[:] = cl.contact_pressure_derivative(local)

    def _scaled_separation(self) -> float:
        """U from its one global dof, the same number on every rank."""
        return self._real_value(self.U)

    def _scaled_tilt(self) -> float:
        """B = rho / u_s from its one global dof, the same number on every rank."""
        return self._real_value(self.B)

    def _real_value(self, function) -> float:
        owned = function.function_space.dofmap.index_map.size_local
        value = float(function.x.array[0]) if owned else 0.0
        return self.comm.allreduce(value, op=MPI.SUM)

    def _film_row_step(self) -> float:
        return self.h.value

    # --- one step ---------------------------------------------------------------------------
    def solve(self, t: float, a0: float, history, u_scale: float,
              u_guess) -> SolveResult:
        """Solve at time ``t`` (s) for the BDF rate ``du/dtau = a0 u + history``.

        Args:
            t: time of the new level, s.
            a0: BDF weight of the new u, per unit log time.
            history: the rest of the BDF rate, m per unit log time (a free tilt: ``[u's,
                rho's]``).
            u_scale: u_s, m (the separation at the start of the step).
            u_guess: initial guess of u, m (a free tilt: ``[u, rho]``; the pressure keeps
                its last value).
        """
        self.t.value = t
        self.u_s.value = u_scale
        self.h.value = h = 1.0 / a0
        history_u, history_rise = self._parts(history)
        guess_u, guess_rise = self._parts(u_guess)
        self.hist.value = history_u * h / u_scale
        self.U.x.array[:] = guess_u / u_scale
        if self.free_tilt is not None:
            self.hist_tilt.value = history_rise * h / u_scale
            self.B.x.array[:] = guess_rise / u_scale
        extra = 0
        if self.cavitation is not None:
            self.cavitation.history(t, a0, self._nodal_gap(-np.asarray(history) / a0), u_scale)
            if not self._solved:
                extra = self._cold_start()
        reason, iters, ksp_its, res = self.snes_solve()
        iters += extra
        self._solved = True
        ok = reason > 0 and np.all(np.isfinite(self.state())) and np.isfinite(res)
        return SolveResult(bool(ok), reason, iters, ksp_its, res)

    # --- the time loop's protocol (blocks.BlockModel) --------------------------------------
    def _nodal_gap(self, state):
        """The gap above h_s + d of a state at theta's vertices: u, or u + rho (x_p - x)/L_p
        (m)."""
        u, rise = self._parts(state)
        return u if self.free_tilt is None else u + rise * self._node_lean

    def _cold_start(self) -> int:
        """The first iterate of the first cavitating solve, as in tests/lubrication_1d.py:
        the full film (p_cav far below any pressure: theta = 1), its p clipped at p_cav and
        theta = START_FRACTION where it fell below. Returns its Newton iterations."""
        cav = self.cavitation
        with cav.full_film():
            _, iters, _, _ = self.snes_solve()
        floor = cav.cavitation_pressure / self.p0
        below = self.P.x.array < floor
        self.P.x.array[below] = floor
        cav.theta.x.array[:] = np.where(below, START_FRACTION, 1.0)
        return iters

    def initial_state(self, u0: float, t0: float, stats):
        """A uniform film u0 (m) needs no solve: the state is u0 (flooded, theta = 1), or
        ``[u0, 0]`` for a free tilt (level at t0)."""
        state = u0 if self.free_tilt is None else np.array([u0, 0.0])
        if self.cavitation is not None:
            self.u_s.value, self.U.x.array[:] = u0, 1.0  # the film's volume at t0
            if self.free_tilt is not None:
                self.B.x.array[:] = 0.0
            self.cavitation.start(t0, self._nodal_gap(state))
        return state

    def solve_step(self, t, a0, history, u_n, prediction) -> SolveResult:
        """One step from the accepted state ``u_n`` (its separation u is the scale, m),
        guessing the prediction when its smallest gap is positive."""
        guess = prediction if self.smallest_gap(prediction) > 0 else u_n
        return self.solve(t, a0, history, u_scale=self._parts(u_n)[0], u_guess=guess)

    def state(self):
        """u (m), or ``[u, rho]`` (m) for a free tilt, of the last solve."""
        if self.free_tilt is None:
            return self.separation
        return np.array([self.separation, self._scaled_tilt() * self.u_s.value])

    def admissible(self, state) -> bool:
        return self.smallest_gap(state) > 0

    def error(self, history, h, state) -> float:
        """|du| / u; for a free tilt the largest of ``(|du| + |drho (x_p - x)/L_p|) / gap`` at
        the pad's two x ends."""
        from .stepping import error_estimate, error_gap

        if self.free_tilt is None:
            return self.comm.bcast(error_estimate(history, h, state), root=0)
        du, drise = error_gap(history, h, state)
        gaps = state[0] + self._edge_shape + state[1] * self._edge_lean
        err = float(np.max((du + drise * np.abs(self._edge_lean)) / gaps))
        return self.comm.bcast(err, root=0)

    def save(self) -> None:
        self._saved = self.P.x.array.copy()
        if self.cavitation is not None:
            self.cavitation.accept(self.t.value, self._nodal_gap(self.state()))

    def restore(self) -> None:
        self.P.x.array[:] = self._saved
        if self.cavitation is not None:
            self.cavitation.restore()

    def step_failure(self, why, t, u_n, result, min_step):
        from .integrate import StepFailure

        gap = (f"smallest gap {self.smallest_gap(u_n):.6g} m, " if self.free_tilt is not None
               else "")
        return StepFailure(
            f"no time step possible at t = {t:.6g} s (u = {self._parts(u_n)[0]:.6g} m, {gap}"
            f"scaled residual {result.residual:.3g}, SNES reason {result.reason}, rejected "
            f"for {why} down to a step dt/t = {min_step:g}): {_ADVICE[why]}")

    def row(self, level) -> dict:
        """Block means at an accepted level; at t0 (no solve yet) the fluid carries what the
        contact does not, ``p0 - p_cont(u0)``."""
        cl, (u, rise) = self.closures, self._parts(level.u)
        if self.free_tilt is None:
            pc = float(cl.contact_pressure(np.array([u]))[0])
            film = float(cl.normal_stress(np.array([u]))[0]) - pc  # a disjoining film's Pi
            area = cl.contact_area_ratio(np.array([u]))
            area = float(area[0]) if area is not None else None
        else:
            pc, area, film = self._mean_local_contact(u, rise)
        row = {"separation_m": u,
               "contact_area_ratio": area,
               "contact_pressure_pa": pc,
               "fluid_pressure_pa": self.mean_block_pressure() if self._solved
               else (0.0 if self.held is not None else self.p0 - pc - film),
               "fluid_volume_m3": self.fluid_volume(level.u)}
        if self.sliding is not None:
            row |= self.friction_row(level.t, pc, film)
        if self.free_tilt is not None:
            row |= {"tilt_rad": rise / self.plate_length,
                    "smallest_gap_m": self.smallest_gap(level.u)}
        return row

    def friction_row(self, t: float, contact_pressure: float, disjoining: float) -> dict:
        """The sliding columns at the last solve (time ``t``, s; the blocks' means of p_cont
        and Pi, Pa; before the first solve the film carries p0 - p_cont - Pi uniformly, or
        nothing when held)."""
        contact_load = self.block_area * contact_pressure
        film_load = self.block_area * disjoining
        if not self._solved:
            fluid = (0.0 if self.held is not None
                     else self.p0 * self.block_area - contact_load - film_load)
            mean = fluid / self.block_area
            return sliding_row(self.sliding, t, contact_load, fluid, 0.0, (mean, mean),
                               disjoining_load=film_load)
        fluid = self.p0 * self.integral_form(self._pad_pressure)
        drag = self.integral_form(self._drag)
        values = self.P.x.array
        low = self.comm.allreduce(float(np.min(values, initial=np.inf)), op=MPI.MIN)
        high = self.comm.allreduce(float(np.max(values, initial=-np.inf)), op=MPI.MAX)
        return sliding_row(self.sliding, t, contact_load, fluid, drag,
                           (self.p0 * low, self.p0 * high), self.cavitated_area_ratio(),
                           film_load)

    def cavitated_area_ratio(self) -> float:
        """The pad's area where theta < 1 (lumped, vertex by vertex) over its area; 0 in the
        full film."""
        if self.cavitation is None:
            return 0.0
        return self.cavitation.cavitated_area(self.integral_form) / self.area

    def field_spaces(self) -> dict:
        """The pressure; a sliding block adds its film gap ``gap`` = h (m)."""
        return ({"pressure": self.V} | ({"gap": self.V} if self.sliding is not None else {})
                | ({"theta": self.cavitation.V} if self.cavitation is not None else {}))

    def fields(self, level) -> dict:
        out = {"pressure": self.pressure_field()}
        if self.sliding is not None:
            gap = dolfinx.fem.Function(self.V, name="gap")
            gap.interpolate(dolfinx.fem.Expression(
                self.gap, self.V.element.interpolation_points))
            out["gap"] = gap
        if self.cavitation is not None:
            out["theta"] = self.cavitation.theta
        return out

    def facts(self) -> dict:
        """The transient solve's linear solver for summary.json."""
        return {"full": {"linear_solver": self.linear_solver}}

    # --- derived quantities at the last solution --------------------------------------------
    @property
    def separation(self) -> float:
        """u of the last solve, m."""
        return self._scaled_separation() * self.u_s.value

    def mean_block_pressure(self) -> float:
        """Fluid pressure averaged over the blocks, Pa."""
        s = self.comm.allreduce(dolfinx.fem.assemble_scalar(self._block_pressure), op=MPI.SUM)
        return self.p0 * s / self.block_area

    def fluid_volume(self, state) -> float:
        """Fluid in the film and the resolved channels, int theta h dA (lumped with
        cavitation: the film rows' own storage, at the last solve or t0), m^3, for the state
        u or ``[u, rho]`` (m)."""
        if self.cavitation is not None:
            return self.cavitation.fluid_volume(self.integral_form)
        u, rise = self._parts(state)
        tilted = rise * self.lean_volume if self.free_tilt is not None else 0.0
        return u * self.area + self.shape_volume + self.depth_volume + tilted

    def sample(self, points: np.ndarray) -> np.ndarray | None:
        """p (Pa) at ``points`` (rank 0 gets the array; other ranks None)."""
        values = self.sample_function(self.P, points)
        return None if values is None else self.p0 * values
