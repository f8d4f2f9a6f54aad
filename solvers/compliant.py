"""The compliant-block film system: separation field u, pressure field p and one global stress.

The block is a rubber layer of thickness ``h0`` bonded to a rigid plate; its lower surface
deflects as a Winkler layer with the effective modulus ``E_eff(x)`` of its block
(``compliant_modulus``): ``u = Z + (h0 / E_eff) sigma``, ``sigma = p + p_cont(u) + Pi(u)``
(``Pi`` a disjoining film's pressure, ``physics.interface``; 0 without one), with the plate
position ``Z`` one global unknown. Unknowns (docs/compliant.md):

- ``W``: log separation, ``u = u_s exp(W)`` (Lagrange P1), so ``u > 0`` by construction;
- ``P = p / p0`` (Lagrange P1), ``P = 0`` on the drains;
- ``G``: the plate stress, one real dof: ``Lambda(x) = -(E_eff/h0) Z = p0 (1 + kappa_r) G
  E_eff(x) / E_ref`` with ``kappa = E_eff u_s / (h0 p0)`` and ``E_ref`` the smallest block
  modulus, so ``G -> 1`` for a soft layer and ``G -> -u / u_s`` for a stiff one.

Equations, all integrated with the vertex (lumped) quadrature, so the closures evaluated at the
nodes are exact and the mass is lumped (docs/design.md s. 7):

    film (P rows):    du/dtau + t div q = 0, q the film's flux terms (-k(h) grad p, and under
                      sliding the Couette flux (U/2) h e_x), h = u + h_s(x) + d(x)
    layer (W rows):   [P + p_cont(u)/p0 - Lambda/p0 - kappa u/u_s] / (1 + kappa) = 0
    force (G row):    [int_blocks (p + p_cont) dA + int_channels p dA] / F_N - 1 = 0
                      (force control), or the plate held at Z = u_held (gap control:
                      ``G = -kappa_r u_held / (u_s (1 + kappa_r))``, the normal force an output)

A smooth pair (no contact law) gets ``WallContact``, a stiff wall at ``u ~ 1 nm`` that stands in
for ``u >= 0`` where the layer's edges close.
In resolved channels the rubber is the channel floor: the same layer balance holds with
``E_eff = E`` and ``h = u + d`` (``u`` is the separation the floor would have without the
channel; the contact it implies there is not counted in the force balance).
The closures enter as P1 fields of their nodal value and derivative at the Newton iterate
(exact Jacobian).

A free tilt (``free_tilt``; docs/sliding.md) adds the plate's rotation about y as a second
real unknown, the tilt rise ``rho`` (m), algebraic like the plate stress: the plate's face
lies ``rho (x_p - x)/L_p`` lower than at the pivot ``x_p``, so the layer balance gains
``+ kappa (rho / u_s) (x_p - x)/L_p``, and its row is the moment balance about the pivot
``int (x_p - x)(p + p_cont) dA = T F_x`` (the friction ``F_x`` acting ``T`` below the plate,
while sliding), as for the rigid block (``rigid.RigidFilm``).

Mass-conserving cavitation (``cavitation_pressure`` given; JFO / Elrod-Adams, docs/sliding.md)
is the part ``cavitation.Cavitation``, as for ``rigid.RigidFilm``: the fluid fraction theta in
the same SNES, the film rows storing ``d(theta h)/dtau``, the Couette flux carrying ``theta h``,
one row ``min(pi, 1 - theta)`` per vertex; the first solve (the initial data) is the full
film.

Under sliding the Couette flux advects the layer's gap ``h(x)`` at ``U/2`` along +x (the layer
follows its pressure, so p is advected with it). The film rows then carry the upwinding
streamline diffusion ``(|U| h_e / 4) du/dx dv/dx`` of the layer's separation u (``h_e`` the
cell diameter: the artificial diffusion of full upwinding at the advection speed ``U/2``;
the shape ``h_s`` is a known source, not diffused), so that the pressure
stays free of oscillations at any Peclet number ``U L / (k p0 / h)`` (docs/sliding.md). The film rows are ``treadsim/physics/film.py``'s terms. This module solves
one step and implements ``blocks.BlockModel``; the time loop is ``integrate``, the output
``treadsim.outputs.run_output``.
"""

from __future__ import annotations

import contextlib
import math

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
from .compliant_modulus import effective_modulus  # noqa: E402

COMPLIANT_DEFAULTS = {"snes_linesearch_type": "bt", "snes_max_it": 40}
"""Over ``options.transient_defaults``: a backtracking line search for the stiff contact law."""

LAYER_ITERATIVE = {
    "fieldsplit_film_pc_type": "python",
    "fieldsplit_film_pc_python_type": "treadsim.solvers.compliant.LayerElimination",
    "fieldsplit_film_layer_pc_fieldsplit_type": "schur",
    "fieldsplit_film_layer_pc_fieldsplit_schur_fact_type": "full",
    "fieldsplit_film_layer_pc_fieldsplit_schur_precondition": "selfp",  # exact: A_WW diagonal
    "fieldsplit_film_layer_fieldsplit_separation_ksp_type": "preonly",
    "fieldsplit_film_layer_fieldsplit_separation_pc_type": "jacobi",
    "fieldsplit_film_layer_fieldsplit_pressure_ksp_type": "preonly",
    "fieldsplit_film_layer_fieldsplit_pressure_pc_type": "gamg",
    "fieldsplit_film_layer_fieldsplit_pressure_mg_levels_ksp_type": "richardson",
    "fieldsplit_film_layer_fieldsplit_pressure_mg_levels_pc_type": "sor",
    "fieldsplit_film_layer_fieldsplit_pressure_pc_gamg_reuse_interpolation": True,
}
"""Over ``options.TRANSIENT_ITERATIVE``: the film block [P, W] by ``LayerElimination``."""


class LayerElimination:
    """A PETSc python PC of the film block ``[A_PP A_PW; A_WP A_WW]`` (the pressure and
    separation rows and columns of the Jacobian, without the real dofs).

    The layer rows are lumped, so ``A_WW`` is diagonal and ``A_WP`` too: eliminating W is
    exact and leaves ``S = A_PP - A_PW A_WW^-1 A_WP``, the film's Poisson operator plus a
    positive storage diagonal, for GAMG. The film block's P1 fields share one dof layout, so
    each rank's rows are its P dofs, then its W dofs (first and second half). At t = 0 (the
    initial data) ``A_PP`` alone is 0 off the drains: GAMG on the whole block fails there.
    Options under ``<prefix>layer_`` (``LAYER_ITERATIVE``).
    """

    inner = None

    def setUp(self, pc) -> None:
        operator, matrix = pc.getOperators()
        if self.inner is None:
            lo, hi = matrix.getOwnershipRange()
            half = lo + (hi - lo) // 2
            index = lambda a, b: PETSc.IS().createGeneral(  # noqa: E731
                np.arange(a, b, dtype=PETSc.IntType), comm=matrix.comm)
            self.inner = PETSc.PC().create(matrix.comm)
            self.inner.setOptionsPrefix(pc.getOptionsPrefix() + "layer_")
            self.inner.setType(PETSc.PC.Type.FIELDSPLIT)
            self.inner.setFieldSplitIS(("separation", index(half, hi)),
                                       ("pressure", index(lo, half)))
            self.inner.setFromOptions()
        self.inner.setOperators(operator, matrix)
        self.inner.setUp()

    def apply(self, pc, x, y) -> None:
        self.inner.apply(x, y)


WALL_SEPARATION = 1e-9
"""u_wall, m: the separation where the wall of a smooth pair carries p0 (``WallContact``)."""


class WallContact:
    """The contact law of a smooth pair for a compliant layer: ``p0 exp(1 - u / u_wall)``, Pa.

    A smooth pair has no contact law, but a soft layer's edges close (``p = 0`` there, so the
    layer pushes the surface down to the substrate). This stiff wall stands in for the
    constraint ``u >= 0`` and its reaction; it is negligible above a few ``u_wall`` and the
    sealed edges sit at about ``u_wall``. It replaces the scene's absent contact law
    (``Closures.with_contact``); it has no contact area.
    """

    def __init__(self, nominal_pressure: float, wall: float = WALL_SEPARATION):
        self.p0, self.wall = float(nominal_pressure), float(wall)

    def pressure(self, u):
        return self.p0 * np.exp(1.0 - np.asarray(u, dtype=float) / self.wall)

    def pressure_derivative(self, u):
        return -self.pressure(u) / self.wall


LARGEST_LOG_GAP = 100.0
"""The largest ln(u/u_s) the closures are evaluated at (e^100 ~ 3e43: u and u^3 stay finite)."""

COLUMNS = ("min_separation_m", "max_separation_m", "centre_separation_m", "plate_stress_pa",
           "volume_balance_error")
"""The compliant run's columns of timeseries.csv beyond the common ones."""


class CompliantFilm(FilmBlock):
    """The coupled (u, p, Lambda) system of a compliant layer on a meshed pad
    (a ``blocks.BlockModel``).

    Args:
        pad: a ``treadsim.geometry.pad.PadMesh``.
        closures: contact and flow-factor closures of u (``treadsim.physics.closures``).
        viscosity: eta, Pa s.  nominal_pressure: p0 = F_N / A_blocks, Pa.
        youngs_modulus: E, Pa.  thickness: h0, m.
        scene_options: the scene's ``numerics.petsc_options`` (over
            ``options.transient_defaults`` and ``COMPLIANT_DEFAULTS``).  command_line: PETSc words of the command line.
        modulus_scale: factor on every E_eff (tests of the stiff limit), dimensionless.
        fluxes: the film's flux terms (``treadsim.physics.film.flux_terms``).
        geometry: the scene's geometry, for the shape ``h_s(x)`` of its blocks
            (``treadsim.physics.shape``); None: flat.
        sliding: ``(velocity m/s, start s, contact_coefficient)``: the streamline diffusion
            of the advected gap and the friction columns (``SLIDING_COLUMNS``); None: a
            standing block.
        law: the fluid's ``physics.rheology.FlowLaw`` for the drag (its flux is in
            ``fluxes``); None: Newtonian with ``viscosity``.
        free_tilt: ``(pivot x m, plate length m, lever arm m)``: the plate's rotation about y
            is free; None: held level.
        held_separation: gap control: the plate held where the unloaded layer's surface lies
            this far (m) above the substrate (at the pivot, for a free tilt); None: force
            control.
        cavitation_pressure: p_cav (Pa, gauge) of mass-conserving cavitation; None: a full
            film.
        linear_solver: ``numerics.linear_solver``: auto, direct (MUMPS LU) or iterative
            (FGMRES with the real dofs' Schur complement and GAMG, docs/solver.md).
    """

    columns = COLUMNS
    snapshot_name = "fields"
    profile = ("separation u (m)", True)

    def __init__(self, pad, closures, viscosity: float, nominal_pressure: float,
                 youngs_modulus: float, thickness: float, scene_options: dict | None = None,
                 command_line: list[str] = (), modulus_scale: float = 1.0, fluxes=None,
                 geometry=None, sliding: tuple[float, float, float] | None = None,
                 free_tilt: tuple[float, float, float] | None = None,
                 held_separation: float | None = None,
                 cavitation_pressure: float | None = None, law: FlowLaw | None = None,
                 linear_solver: str = "auto"):
        self.pad = pad
        self.law = law or Newtonian(float(viscosity))
        if not self.law.linear:
            self.regularization = dolfinx.fem.Constant(pad.mesh, PETSc.ScalarType(1.0))
        cavitating = cavitation_pressure is not None
        self.cavitation = Cavitation(pad, cavitation_pressure, nominal_pressure) \
            if cavitating else None
        """The ``cavitation.Cavitation`` part (mass-conserving cavitation), None: a full film."""
        cav = self.cavitation
        self.held = held_separation
        self.free_tilt = free_tilt
        self.wall = None
        """u_wall of a smooth pair's ``WallContact`` (m), None: the scene's contact law."""
        if closures.contact_choice == "none":
            self.wall = WALL_SEPARATION
            closures = closures.with_contact("wall", WallContact(nominal_pressure, self.wall),
                                             {"compliant_wall_separation_m": self.wall})
        self.closures = closures
        self.eta, self.p0, self.h0 = float(viscosity), float(nominal_pressure), float(thickness)
        self.youngs_modulus = float(youngs_modulus)
        mesh = pad.mesh
        self.comm = mesh.comm
        self.e_eff, self.blocks = effective_modulus(pad, youngs_modulus, thickness)
        self.e_eff.x.array[:] *= modulus_scale
        self.blocks = [type(b)(b.area, b.mean_psi, b.effective_modulus * modulus_scale)
                       for b in self.blocks]
        self.e_ref = min(b.effective_modulus for b in self.blocks)
        self.Vp = dolfinx.fem.functionspace(mesh, ("Lagrange", 1))
        self.Vu = dolfinx.fem.functionspace(mesh, ("Lagrange", 1))
        self.R = dolfinx.fem.functionspace(mesh, basix.ufl.real_element(mesh.basix_cell(), ()))
        self.P = dolfinx.fem.Function(self.Vp, name="scaled_pressure")
        self.W = dolfinx.fem.Function(self.Vu, name="log_separation")
        self.G = dolfinx.fem.Function(self.R, name="scaled_plate_stress")
        spaces = [self.Vp, self.Vu, self.R]
        if free_tilt is not None:  # the tilt rise rho = u_s B: its own real space
            self.R_tilt = dolfinx.fem.functionspace(
                mesh, basix.ufl.real_element(mesh.basix_cell(), ()))
            self.B = dolfinx.fem.Function(self.R_tilt, name="scaled_tilt_rise")
            spaces.append(self.R_tilt)
        if cavitating:
            spaces.append(cav.V)
        q, w, r, *extra_test = ufl.TestFunctions(ufl.MixedFunctionSpace(*spaces))
        tilt_test = extra_test[:1] if free_tilt is not None else []
        self._rise = 0.0  # rho of the last accepted level, m

        c = lambda v=0.0: dolfinx.fem.Constant(mesh, PETSc.ScalarType(v))  # noqa: E731
        self.t, self.u_s, self.a0 = c(1.0), c(1.0), c(1.0)
        fn = lambda name: dolfinx.fem.Function(self.Vu, name=name)  # noqa: E731
        self.hist, self.u_star = fn("history"), fn("u_star")
        self.pc, self.dpc, self.phi, self.dphi = fn("pc"), fn("dpc"), fn("phi"), fn("dphi")
        self.u_field = fn("separation")
        self.depth, self.chi = channel_depth(pad), self._block_indicator()

        dxv = ufl.Measure("dx", domain=mesh, metadata=LUMPED)
        self._dxv = dxv
        self.block_area = float(pad.block_area)
        one = c(1.0)
        self.area = self.integral(one * dxv)
        self.depth_volume = self.integral(self.depth * dxv)

        u = self.u_s * ufl.exp(self.W)
        pc = self.pc + self.dpc * (u - self.u_star)
        phi = self.phi + self.dphi * (u - self.u_star)
        self.shape = (0.0 if geometry is None
                      else shape_height_ufl(geometry, ufl.SpatialCoordinate(mesh)[0]))
        self.gap = u + self.shape + self.depth
        self.shape_volume = self.integral(self.shape * dxv) if geometry is not None else 0.0
        fields = self.film_fields(phi, cav)
        fluxes = [f(fields) for f in (fluxes or flux_terms())]
        self.slot = fields.slot
        inv_ab = 1.0 / self.block_area
        # film rows: [du/dtau + t div q] / (u_s A_blocks), lumped; with theta the stored
        # d(theta h)/dtau / u_s = a0 theta h / u_s + sum_k c_k theta_k h_k / u_s
        fraction = cav.theta if cavitating else 1.0
        rate = (self.a0 * u / self.u_s + self.hist if not cavitating else
                cav.stored(self.gap, self.shape + self.depth, self.u_s, self.a0, 1.0))
        film = (storage(rate, q) + self.t / self.u_s * transport(fluxes, q)) * inv_ab * dxv
        self.sliding = sliding
        if sliding is not None:
            velocity, start, mu_contact = sliding
            self.speed = sliding_speed(self.t, velocity, start)
            upwind = abs(self.speed) * ufl.CellDiameter(mesh) / 4.0
            # the layer's own u is upwinded: the shape's h_s(x) is a known source (diffusing
            # it would add |U| h_e h_s''/4, an O(h_e) error on a crown)
            film += (self.t / self.u_s * upwind * fraction * u.dx(0) * q.dx(0)) * inv_ab * dxv
            self.columns = COLUMNS + SLIDING_COLUMNS
            self.profile = ("fluid pressure p (Pa)", False)
        kappa = self.e_eff * self.u_s / (self.h0 * self.p0)
        kappa_r = self.e_ref * self.u_s / (self.h0 * self.p0)
        lam = (1.0 + kappa_r) * self.G * self.e_eff / self.e_ref
        # correction: a non-local deflection beyond the local one, m (0 here; the 3D block of
        # solvers/elastic_film.py sets it)
        self.correction = fn("correction")
        sigma = normal_stress(pc, u, self.closures.interface)  # p_cont + Pi
        balance = self.P + sigma / self.p0 - lam - kappa * (u - self.correction) / self.u_s
        forms, unknowns = [], [self.P, self.W, self.G]
        if free_tilt is not None:
            pivot, self.plate_length, lever = map(float, free_tilt)
            arm = pivot - ufl.SpatialCoordinate(mesh)[0]
            balance = balance + kappa * self.B * arm / self.plate_length
            # [int (x_p - x)(p + p_cont) dA - T F_x] / (F_N L_p), F_N = p0 A_blocks
            moment = arm * (self.P + self.chi * sigma / self.p0)
            if sliding is not None:
                on = sliding_speed(self.t, 1.0, start)  # 1 while sliding: the friction acts
                drag = drag_stress(self.law, self.speed, self.gap, self.p0 * self.P, fraction,
                                   fields.slot)
                # the drag's moment only while sliding (at rest the drag is 0, but a power
                # law's K (U/h)^n has an infinite derivative at U = 0: a NaN in this row)
                moment = moment - lever * friction(
                    on * self.chi * pc, ufl.conditional(ufl.gt(self.t, start), drag, 0.0),
                    mu_contact) / self.p0
            forms = [moment / self.plate_length * tilt_test[0] * inv_ab * dxv]
            unknowns.append(self.B)
            self.columns = self.columns + ("tilt_rad",)
        layer = balance / (1.0 + kappa) * w * inv_ab * dxv
        if held_separation is None:
            force = (self.P + self.chi * (sigma / self.p0 - 1.0)) * r * inv_ab * dxv
        else:  # Z = u_held: Lambda_ref = -(E_ref/h0) u_held = p0 (1 + kappa_r) G
            self.u_held = c(held_separation)
            force = (self.G + kappa_r / (1.0 + kappa_r) * self.u_held / self.u_s) * r * inv_ab \
                * dxv
        if cavitating:
            # weighted like the film rows (a0 + t), so that the SNES's norm test sees both
            forms.append(cav.rows(self.p0 * self.P, self.a0 + self.t, extra_test[-1], inv_ab))
            unknowns.append(cav.theta)
            cav.report(self.gap)
        options = COMPLIANT_DEFAULTS | (
            {"snes_max_it": CAVITATION_MAX_IT} if cavitating else {}) | (
            SLOT_OPTIONS if self.slot is not None else {})
        self.setup_problem([film, layer, force] + forms, unknowns, self.Vp, "compliant",
                           options, scene_options, command_line,
                           reals=[self.G] + ([self.B] if free_tilt else []),
                           linear_solver=linear_choice(linear_solver, cavitating),
                           iterative_options=LAYER_ITERATIVE)
        self.n_owned = self.Vu.dofmap.index_map.size_local
        self.lumped_mass = self._lumped_mass()
        self._forms_cache = {}
        if sliding is not None:
            # drag on the substrate = the block's whole horizontal fluid force (docs/sliding.md)
            self._drag = dolfinx.fem.form(
                drag_stress(self.law, self.speed, self.gap, self.p0 * self.P, fraction,
                            fields.slot) * dxv)
            self._pad_pressure = dolfinx.fem.form(self.P * dxv)

    # --- set-up helpers -------------------------------------------------------------------
    def _block_indicator(self):
        """The blocks' indicator as a DG0 field from the cell tags."""
        Q = dolfinx.fem.functionspace(self.pad.mesh, ("DG", 0))
        chi = dolfinx.fem.Function(Q, name="blocks")
        tags = self.pad.cell_tags
        cells = tags.indices[tags.values == self.pad.groups["blocks"]]
        chi.x.array[Q.dofmap.list[cells].ravel()] = 1.0
        chi.x.scatter_forward()
        return chi

    def _lumped_mass(self) -> np.ndarray:
        """int phi_i dA of each P1 dof (owned and ghost), m^2."""
        v = ufl.TestFunction(self.Vu)
        vec = dolfinx.fem.assemble_vector(dolfinx.fem.form(v * self._dxv))
        vec.scatter_reverse(dolfinx.la.InsertMode.add)
        vec.scatter_forward()
        return vec.array.copy()

    @property
    def dofs(self) -> int:
        """Global number of unknowns (2 P1 fields + 1, + 1 for a free tilt)."""
        return 2 * self.Vu.dofmap.index_map.size_global + 1 + (self.free_tilt is not None)

    # --- closures at the Newton iterate -----------------------------------------------------
    def _update_closures(self) -> None:
        # a wild Newton iterate (an Aitken step of the elastic coupling) may carry w = ln(u/u_s)
        # beyond exp's range: clipped, u stays finite and the iterate is judged by the SNES
        u = self.u_s.value * np.exp(np.minimum(self.W.x.array, LARGEST_LOG_GAP))
        cl = self.closures
        self.u_star.x.array[:] = u
        self.pc.x.array[:] = cl.contact_pressure(u)
        self.dpc.x.array[:] = cl.contact_pressure_derivative(u)
        self.phi.x.array[:] = cl.flow_factor(u)
        self.dphi.x.array[:] = cl.flow_factor_derivative(u)

    def _film_row_step(self) -> float:
        return 1.0

    def plate_stress_scaled(self) -> float:
        """G from its one global dof, the same number on every rank."""
        return self._real_value(self.G)

    def tilt_rise(self) -> float:
        """rho of the last solve, m (0 for a held plate), the same on every rank."""
        if self.free_tilt is None:
            return 0.0
        return self._real_value(self.B) * self.u_s.value

    def _real_value(self, function) -> float:
        owned = function.function_space.dofmap.index_map.size_local
        value = float(function.x.array[0]) if owned else 0.0
        return self.comm.allreduce(value, op=MPI.SUM)

    # --- one step ---------------------------------------------------------------------------
    def solve(self, t: float, a0: float, history: np.ndarray, u_scale: float,
              u_guess: np.ndarray, plate_stress: float) -> SolveResult:
        """Solve at time ``t`` (s) for the BDF rate ``du/dtau = a0 u + history`` at each node.

        Args:
            t: time of the new level, s (0 with ``a0 = 1``, ``history = -u0``: the
                consistent initial data for the separation ``u0`` off the drains).
            a0: BDF weight of the new u, per unit log time.
            history: the rest of the BDF rate per node, m per unit log time (local array).
            u_scale: u_s, m.  u_guess: initial guess of u per node, m (> 0).
            plate_stress: initial guess of Lambda at the reference modulus, Pa.
        """
        self.t.value = t
        self.u_s.value = u_scale
        self.a0.value = a0
        self.hist.x.array[:] = history / u_scale
        self.W.x.array[:] = np.log(u_guess / u_scale)
        kappa_r = self.e_ref * u_scale / (self.h0 * self.p0)
        self.G.x.array[:] = plate_stress / (self.p0 * (1.0 + kappa_r))
        if self.free_tilt is not None:  # from the last accepted rise
            self.B.x.array[:] = self._rise / u_scale
        full = contextlib.nullcontext()
        if self.cavitation is not None:
            self.cavitation.history(t, a0, -history / a0, u_scale)
            if t == 0.0:  # the initial data are the full film: theta = 1
                full = self.cavitation.full_film()
        with full:
            reason, iters, ksp_its, res = self.snes_solve()
        finite = self.comm.allreduce(bool(np.all(np.isfinite(self.W.x.array))
                                          and np.all(np.isfinite(self.P.x.array))),
                                     op=MPI.LAND)
        ok = reason > 0 and finite and np.isfinite(res)
        if ok:
            self.u_field.x.array[:] = u_scale * np.exp(self.W.x.array)
        return SolveResult(bool(ok), reason, iters, ksp_its, res)

    def initial_guess(self, u0: float) -> tuple[np.ndarray, float]:
        """A guess of the consistent initial data: nodal u (m) and Lambda at E_ref (Pa).

        Off the drains ``u = u0``; the plate stress from the force balance with a uniform film,
        ``Lambda = p0 - (E_ref/h0) u0 + p_cont(u0)`` (gap control: the held plate's
        ``-(E_ref/h0) u0``); at the drains (``p = 0``) the root of
        ``p_cont(u) - (E/h0) u = Lambda E/E_ref`` by bisection in log u (the left side falls
        with u), so Newton starts next to the drains' sealed or open state.
        """
        n = len(self.W.x.array)
        u = np.full(n, u0)
        pc0 = float(self.closures.normal_stress(np.array([u0]))[0])
        lam = (self.p0 + pc0 if self.held is None else 0.0) - self.e_ref / self.h0 * u0
        v = ufl.TestFunction(self.Vu)
        vec = dolfinx.fem.assemble_vector(dolfinx.fem.form(self.e_eff * v * self._dxv))
        vec.scatter_reverse(dolfinx.la.InsertMode.add)
        vec.scatter_forward()
        e_node = vec.array[self.drain_dofs] / self.lumped_mass[self.drain_dofs]
        target = lam * e_node / self.e_ref
        lo = np.full(len(e_node), math.log(1e-6 * u0))
        hi = np.full(len(e_node), math.log(10.0 * u0))
        f = lambda lu: (self.closures.normal_stress(np.exp(lu))  # noqa: E731
                        - e_node / self.h0 * np.exp(lu) - target)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            above = f(mid) > 0  # root above mid
            lo = np.where(above, mid, lo)
            hi = np.where(above, hi, mid)
        u[self.drain_dofs] = np.exp(0.5 * (lo + hi))
        return u, lam

    # --- the time loop's protocol (blocks.BlockModel) --------------------------------------
    def initial_state(self, u0: float, t0: float, stats) -> np.ndarray:
        """Consistent initial data for a film of separation ``u0`` (m) at ``t0`` (s): ``u = u0``
        off the drains, the drains' own separation from the layer balance with ``p = 0``, the
        pressure and plate stress that go with them; returns the nodal u.

        Raises:
            StepFailure: when the algebraic solve does not converge.
        """
        from .integrate import StepFailure

        n = len(self.W.x.array)
        guess, lam = self.initial_guess(u0)
        res = self.solve(0.0, 1.0, -u0 * np.ones(n), u_scale=u0, u_guess=guess,
                         plate_stress=lam)
        stats.snes_iterations += res.snes_iterations
        if not res.converged:
            raise StepFailure(
                f"no consistent initial state at t = {t0:.6g} s, u = {u0:.6g} m (scaled "
                f"residual {res.residual:.3g}, SNES reason {res.reason}): check "
                f"load.nominal_pressure against the contact law and load.initial_separation, "
                f"allow more Newton iterations ('-- -snes_max_it 80'), or try "
                f"'-- -snes_monitor'")
        if self.cavitation is not None:
            self.cavitation.start(t0, self.separation_nodes.copy())
        self._v0 = self.fluid_volume()
        self.max_volume_balance_error, self.min_separation = 0.0, math.inf
        line = self.centre_line()
        on_line = self.sample_function(self.u_field, line)  # NaN in a drained channel
        middle = None
        if self.comm.rank == 0:
            inside = np.flatnonzero(np.isfinite(on_line))
            middle = int(inside[np.argmin(np.abs(inside - len(line) // 2))])
        middle = self.comm.bcast(middle, root=0)
        self._centre = line[middle: middle + 1]  # the pad's centre, or the nearest block point
        return self.separation_nodes.copy()

    def solve_step(self, t, a0, history, u_n, prediction) -> SolveResult:
        """One step from the accepted nodal ``u_n`` (m): the scale is its lumped mean, the
        guess the prediction where it stays above ``0.2 u_n``."""
        guess = np.where(prediction > 0.2 * u_n, prediction, u_n)
        u_scale = self.comm.allreduce(float(np.dot(self.lumped_mass[: self.n_owned],
                                                   u_n[: self.n_owned])), op=MPI.SUM) / self.area
        return self.solve(t, a0, history, u_scale=u_scale, u_guess=guess,
                          plate_stress=self._saved[3])

    def state(self) -> np.ndarray:
        return self.separation_nodes.copy()

    def admissible(self, state) -> bool:
        return True  # u = u_s exp(W) > 0 by construction

    def error(self, history, h, state) -> float:
        """The area-weighted rms over the owned nodes of |local error| / u (a node that seals
        does not stall the whole pad, as a max would)."""
        from .stepping import error_gap

        gap = error_gap(history, h, state)[: self.n_owned]
        m = self.lumped_mass[: self.n_owned]
        sums = self.comm.allreduce(np.array([
            float(np.sum(m * (gap / state[: self.n_owned]) ** 2)), float(np.sum(m))]),
            op=MPI.SUM)
        return math.sqrt(sums[0] / sums[1])

    def save(self) -> None:
        self._saved = (self.P.x.array.copy(), self.W.x.array.copy(), self.G.x.array.copy(),
                       self.plate_stress())
        self._rise = self.tilt_rise()
        if self.cavitation is not None:
            self.cavitation.accept(self.t.value, self.separation_nodes.copy())

    def restore(self) -> None:
        self.P.x.array[:], self.W.x.array[:], self.G.x.array[:] = self._saved[:3]
        if self.cavitation is not None:
            self.cavitation.restore()

    def step_failure(self, why, t, u_n, result, min_step):
        from .integrate import StepFailure

        umin = self.comm.allreduce(float(u_n[: self.n_owned].min()), op=MPI.MIN)
        return StepFailure(
            f"no time step possible at t = {t:.6g} s (min u = {umin:.6g} "
            f"m, scaled residual {result.residual:.3g}, SNES reason {result.reason}, "
            f"rejected for {why}): try a larger numerics.time_tolerance, a different "
            f"numerics.mesh_size, a contact law (surface.model) if the edges close, "
            f"or '-- -snes_monitor' to see the Newton history")

    def row(self, level) -> dict:
        """Block means, the separation's extremes and centre value, the plate stress and the
        volume balance ``|V + outflow - V0| / V0`` at an accepted level."""
        m = self.block_means()
        lo, hi = self.extremes()
        volume = self.fluid_volume(level.u)
        balance = abs(volume + level.outflow - self._v0) / self._v0
        self.max_volume_balance_error = max(self.max_volume_balance_error, balance)
        self.min_separation = min(self.min_separation, lo)
        uc = self.sample_function(self.u_field, self._centre)
        self.final_plate_stress = self.plate_stress()
        sliding = {} if self.sliding is None else self.friction_row(level.t, m["pc"],
                                                                      m["disjoining"])
        if self.free_tilt is not None:
            sliding["tilt_rad"] = self.tilt_rise() / self.plate_length
        return sliding | {"separation_m": m["u"], "contact_area_ratio": m["area"],
                "contact_pressure_pa": m["pc"], "fluid_pressure_pa": m["p"],
                "fluid_volume_m3": volume, "min_separation_m": lo, "max_separation_m": hi,
                "centre_separation_m": float(uc[0]) if uc is not None else None,
                "plate_stress_pa": self.final_plate_stress, "volume_balance_error": balance}

    def friction_row(self, t: float, contact_pressure: float, disjoining: float) -> dict:
        """The sliding columns at the last solve (time ``t``, s; the blocks' means of p_cont
        and of a disjoining film's Pi, Pa)."""
        contact_load = self.block_area * contact_pressure
        values = self.P.x.array[: self.n_owned]
        low = self.comm.allreduce(float(np.min(values, initial=np.inf)), op=MPI.MIN)
        high = self.comm.allreduce(float(np.max(values, initial=-np.inf)), op=MPI.MAX)
        cavitated = (0.0 if self.cavitation is None
                     else self.cavitation.cavitated_area(self._integral_form) / self.area)
        return sliding_row(self.sliding, t, contact_load,
                           self.p0 * self._integral_form(self._pad_pressure),
                           self._integral_form(self._drag), (self.p0 * low, self.p0 * high),
                           cavitated, self.block_area * disjoining)

    def field_spaces(self) -> dict:
        return {"separation": self.Vu, "pressure": self.Vu} | (
            {"theta": self.cavitation.V} if self.cavitation is not None else {})

    def fields(self, level) -> dict:
        return {"separation": self.u_field, "pressure": self.pressure_field()} | (
            {"theta": self.cavitation.theta} if self.cavitation is not None else {})

    def facts(self) -> dict:
        """The compliant run's numbers for summary.json: the volume balance, the smallest
        separation (m), the last plate stress (Pa), the output files, the wall (m)."""
        return {"compliant": {
            "max_volume_balance_error": self.max_volume_balance_error,
            "min_separation_m": self.min_separation,
            "final_plate_stress_pa": self.final_plate_stress,
            "fields": self.snapshot_name + (".bp" if dolfinx.has_adios2 else ".xdmf"),
            "centre_line_png": "centre_line.png",
            "wall_separation_m": self.wall,
            "linear_solver": self.linear_solver}}

    def structure_numbers(self) -> dict:
        """The Winkler deflection ``p0 h0 / E`` (m) and each block's area (m^2), mean psi
        (m^2), effective modulus (Pa) and deflection ``p0 h0 / E_eff`` (m)."""
        p0, h0 = self.p0, self.h0
        return {"winkler_deflection_m": p0 * h0 / self.youngs_modulus,
                "blocks": [{"area_m2": b.area, "mean_psi_m2": b.mean_psi,
                            "effective_modulus_pa": b.effective_modulus,
                            "deflection_m": p0 * h0 / b.effective_modulus}
                           for b in self.blocks]}

    # --- derived quantities at the last solution --------------------------------------------
    @property
    def separation_nodes(self) -> np.ndarray:
        """u at the P1 nodes (owned and ghost) of the last solve, m."""
        return self.u_field.x.array

    def plate_stress(self) -> float:
        """Lambda at the reference (smallest) block modulus, Pa."""
        kappa_r = self.e_ref * self.u_s.value / (self.h0 * self.p0)
        return self.p0 * (1.0 + kappa_r) * self.plate_stress_scaled()

    def _block_mean(self, nodal: np.ndarray) -> float:
        """Mean over the blocks of a nodal field (lumped), in the field's unit."""
        f = self._forms_cache.get("mean")
        if f is None:
            self._tmp = dolfinx.fem.Function(self.Vu)
            f = self._forms_cache["mean"] = dolfinx.fem.form(self._tmp * self.chi * self._dxv)
        self._tmp.x.array[:] = nodal
        return self._integral_form(f) / self.block_area

    def _integral_form(self, f) -> float:
        return self.comm.allreduce(dolfinx.fem.assemble_scalar(f), op=MPI.SUM)

    def block_means(self) -> dict:
        """Block averages of the last solution: u (m), p, p_cont, a disjoining film's Pi (Pa),
        A/A0 or None."""
        u = self.separation_nodes
        cl = self.closures
        area = cl.contact_area_ratio(u)
        pc = cl.contact_pressure(u)
        return {"u": self._block_mean(u), "p": self.p0 * self._block_mean(self.P.x.array),
                "pc": self._block_mean(pc),
                "disjoining": 0.0 if cl.interface is None
                else self._block_mean(cl.normal_stress(u) - pc),
                "area": None if area is None else self._block_mean(area)}

    def extremes(self) -> tuple[float, float]:
        """(min u, max u) over the whole pad, m."""
        u = self.separation_nodes[: self.n_owned]
        lo = float(u.min()) if len(u) else math.inf
        hi = float(u.max()) if len(u) else -math.inf
        return self.comm.allreduce(lo, op=MPI.MIN), self.comm.allreduce(hi, op=MPI.MAX)

    def fluid_volume(self, u_nodes: np.ndarray | None = None) -> float:
        """Fluid in the film and the resolved channels, int theta (u + h_s + d) dA (lumped;
        with cavitation at the last solve), m^3."""
        if self.cavitation is not None:
            return self.cavitation.fluid_volume(self._integral_form)
        u = self.separation_nodes if u_nodes is None else u_nodes
        local = float(np.dot(self.lumped_mass[: self.n_owned], u[: self.n_owned]))
        return self.comm.allreduce(local, op=MPI.SUM) + self.depth_volume + self.shape_volume

    def sample(self, points: np.ndarray) -> np.ndarray | None:
        """The ``profile`` quantity at ``points``: u (m), or p (Pa) of a sliding layer (rank 0
        gets the array; other ranks None). NaN off the mesh."""
        if self.sliding is None:
            return self.sample_function(self.u_field, points)
        values = self.sample_function(self.P, points)
        return None if values is None else self.p0 * values
