"""The film under a 3D elastic block: the compliant layer's system with the 3D body's deflection
(docs/elastic.md).

Partitioned coupling, preconditioned by the Winkler layer. The film rows, the force balance and
the unknowns are ``compliant.CompliantFilm``'s; its layer balance gets a non-local correction
``c(x)``:

    u = Z + (h0 / E_eff) sigma + c,      c = w[sigma] - (h0 / E_eff) sigma

with ``sigma = p + p_cont(u)`` the lower face's normal stress and ``w[sigma, tau]`` the upward
normal displacement of the 3D body's lower face under that traction and, while sliding, the
tangential traction ``tau = mu_c p_cont + drag_stress`` (the asperities' and the film's shear
along +x, ``treadsim.physics.film.drag_stress``), the plate held
(``elastic.ElasticBlock``, MUMPS factorized once). At the fixed point ``u = Z + w[sigma, tau]``
(plus the plate's tilt, when free): the 3D body's deflection on the plate's rigid motion. Each
time step iterates (film SNES solve -> sigma, tau -> 3D solve -> c), accelerated by interface
quasi-Newton (IQN-ILS, ``ElasticFilm._coupled``), until the change of ``c`` is below
``coupling_tolerance`` times the mean separation (rms over the pad). Why partitioned: the film
solve is the existing, hardened SNES system (log separation, the stiff contact law, the
consistent outflow), and the 3D body is linear, so its one factorization serves every
iteration; the Winkler layer inside the film rows is the local part of the body's compliance,
so the iteration only corrects the non-local remainder (iterations measured in
``tests/test_elastic_film.py``).

The film mesh is the pad's (``treadsim.geometry.build_pad``); the body is the same layout
extruded (``treadsim.geometry.extrude.pad_body``); the two exchange nodal values by
non-matching interpolation (``dolfinx.fem.Function.interpolate_nonmatching``, parallel).
The volume balance is the film's own: the rows are unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from treadsim.fem import MPI, PETSc, dolfinx  # noqa: F401 - import order (treadsim.fem)

import ufl  # noqa: E402

from treadsim.physics.film import drag_stress, sliding_speed  # noqa: E402
from treadsim.physics.friction import friction  # noqa: E402

from .blocks import SolveResult  # noqa: E402
from .compliant import CompliantFilm  # noqa: E402
from .elastic import ElasticBlock  # noqa: E402

COUPLING_TOLERANCE = 1e-6
"""Stop when the rms change of the correction is below this fraction of the mean separation."""
MAX_COUPLING_ITERATIONS = 40
FIRST_RELAXATION = 0.5
"""The first update of a step's correction: ``c + 0.5 r`` (then quasi-Newton)."""
MAX_BACKOFFS = 8
"""Halvings of a relaxed correction on which the film solve failed (``ElasticFilm._coupled``)."""
ELASTIC_LAYERS = 4
"""Tetrahedral layers through the block's thickness (P2: quadratic across each)."""


class ElasticFilm(CompliantFilm):
    """The coupled film and 3D elastic block (a ``blocks.BlockModel``).

    Args:
        pad: the film's ``PadMesh``.  body: the block's ``BodyMesh`` (the same footprint).
        poisson_ratio: nu of the rubber, (0, 0.5].
        elastic_solver: ``direct`` or ``iterative`` (``elastic.ElasticBlock``).
        The others (``law``, ``sliding``, ``free_tilt``, ``held_separation``,
        ``cavitation_pressure`` included) as ``compliant.CompliantFilm``: the plate's position
        and tilt are the film's unknowns, the body's deflection is relative to the plate.
    """

    def __init__(self, pad, body, closures, viscosity: float, nominal_pressure: float,
                 youngs_modulus: float, poisson_ratio: float, thickness: float,
                 scene_options: dict | None = None, command_line: list[str] = (),
                 fluxes=None, geometry=None, elastic_solver: str = "direct",
                 coupling_tolerance: float = COUPLING_TOLERANCE, law=None, sliding=None,
                 free_tilt=None, held_separation=None, cavitation_pressure=None):
        super().__init__(pad, closures, viscosity, nominal_pressure, youngs_modulus, thickness,
                         scene_options, command_line, fluxes=fluxes, geometry=geometry, law=law,
                         sliding=sliding, free_tilt=free_tilt,
                         held_separation=held_separation,
                         cavitation_pressure=cavitation_pressure)
        self.body = ElasticBlock(body, youngs_modulus, poisson_ratio, lower="traction",
                                 solver=elastic_solver)
        self.coupling_tolerance = float(coupling_tolerance)
        bmesh = body.mesh
        self._uz = dolfinx.fem.Function(dolfinx.fem.functionspace(bmesh, ("Lagrange", 2)))
        self._face = dolfinx.fem.Function(self.Vu, name="face_deflection")
        self._sigma = dolfinx.fem.Function(self.Vu, name="normal_stress")
        tdim = pad.mesh.topology.dim
        imap = pad.mesh.topology.index_map(tdim)
        self._film_cells = np.arange(imap.size_local + imap.num_ghosts, dtype=np.int32)
        self._to_film = dolfinx.fem.create_interpolation_data(
            self.Vu, self._uz.function_space, self._film_cells, padding=1e-9 * thickness)
        bmesh.topology.create_connectivity(2, 3)
        lower = np.unique(np.concatenate([body.facet_tags.find(t) for n, (d, t)
                                          in body.groups.items()
                                          if d == 2 and (n == "blocks"
                                                         or n.startswith("channels_"))]))
        self._body_cells = np.unique(dolfinx.mesh.compute_incident_entities(
            bmesh.topology, lower.astype(np.int32), 2, 3)).astype(np.int32)
        self._to_body = dolfinx.fem.create_interpolation_data(
            self.body.Vs, self.Vu, self._body_cells, padding=1e-9 * thickness)
        v = ufl.TestFunction(self.Vu)
        vec = dolfinx.fem.assemble_vector(dolfinx.fem.form(self.e_eff * v * self._dxv))
        vec.scatter_reverse(dolfinx.la.InsertMode.add)
        vec.scatter_forward()
        self._layer_compliance = self.h0 * self.lumped_mass / vec.array
        self._shear = dolfinx.fem.Function(self.Vu, name="shear_stress")
        if sliding is not None:
            # tau along +x on the rubber, lumped to the nodes: mu_c p_cont on the blocks (while
            # sliding) plus the film's drag stress (its integral: the block's horizontal fluid
            # force, docs/sliding.md)
            self._contact_nodes = dolfinx.fem.Function(self.Vu)
            on = sliding_speed(self.t, 1.0, sliding[1])
            fraction = self.cavitation.theta if self.cavitation is not None else 1.0
            shear = friction(on * self.chi * self._contact_nodes,
                             drag_stress(self.law, self.speed, self.gap, self.p0 * self.P,
                                         fraction, self.slot), sliding[2])
            self._shear_form = dolfinx.fem.form(shear * v * self._dxv)
        self._saved_correction = np.zeros_like(self.correction.x.array)
        self.coupling_iterations, self.max_coupling_iterations, self.coupling_solves = 0, 0, 0
        self.coupling_backoffs = 0

    @property
    def dofs(self) -> int:
        """The film's unknowns plus the body's."""
        return super().dofs + self.body.dofs

    # --- the 3D body's side -------------------------------------------------------------------
    def face_deflection(self, sigma: np.ndarray, shear: np.ndarray | None = None) -> np.ndarray:
        """w[sigma, tau]: the lower face's upward displacement (m) at the film's nodes for the
        nodal normal stress ``sigma`` (Pa, compressive positive) and tangential traction
        ``shear`` (Pa, along +x on the rubber; None: none) on it, the plate held."""
        self._sigma.x.array[:] = sigma
        self.body.sigma_n.interpolate_nonmatching(self._sigma, self._body_cells, self._to_body)
        self.body.sigma_n.x.scatter_forward()
        self._shear.x.array[:] = 0.0 if shear is None else shear
        self.body.tau_x.interpolate_nonmatching(self._shear, self._body_cells, self._to_body)
        self.body.tau_x.x.scatter_forward()
        self.body.solve()
        self.coupling_solves += 1
        self._uz.interpolate(self.body.u.sub(2))
        self._face.interpolate_nonmatching(self._uz, self._film_cells, self._to_film)
        self._face.x.scatter_forward()
        return self._face.x.array.copy()

    def normal_stress(self) -> np.ndarray:
        """sigma = p + p_cont(u) + Pi(u) at the film's nodes of the last solve, Pa."""
        return self.p0 * self.P.x.array + self.closures.normal_stress(self.separation_nodes)

    def tangential_stress(self) -> np.ndarray | None:
        """tau at the film's nodes of the last solve (Pa, along +x on the rubber): the contact
        shear ``mu_c p_cont`` on the blocks while sliding plus the film's drag stress, lumped;
        None for a standing block."""
        if self.sliding is None:
            return None
        self._contact_nodes.x.array[:] = self.closures.contact_pressure(self.separation_nodes)
        vec = dolfinx.fem.assemble_vector(self._shear_form)
        vec.scatter_reverse(dolfinx.la.InsertMode.add)
        vec.scatter_forward()
        return vec.array / self.lumped_mass

    def _rms(self, values: np.ndarray) -> float:
        m = self.lumped_mass[: self.n_owned]
        sums = self.comm.allreduce(np.array([float(np.sum(m * values[: self.n_owned] ** 2)),
                                             float(np.sum(m))]), op=MPI.SUM)
        return math.sqrt(sums[0] / sums[1])

    # --- the time loop's protocol -------------------------------------------------------------
    def initial_state(self, u0: float, t0: float, stats) -> np.ndarray:
        """The compliant layer's consistent initial data, then coupled to the body."""
        state = super().initial_state(u0, t0, stats)
        n = len(self.W.x.array)
        result = self._coupled(lambda guess: self.solve(0.0, 1.0, -u0 * np.ones(n), u0, guess,
                                                        self.plate_stress()), u0, state)
        if not result.converged:
            from .integrate import StepFailure

            raise StepFailure(f"the film and the 3D block did not couple at t = {t0:.6g} s "
                              f"(reason {result.reason}): try '-- -snes_monitor'")
        if self.cavitation is not None:  # theta's first level: the coupled gap
            self.cavitation.start(t0, self.separation_nodes.copy())
        self._v0 = self.fluid_volume()
        self._saved_correction = self.correction.x.array.copy()
        return self.separation_nodes.copy()

    def solve_step(self, t, a0, history, u_n, prediction) -> SolveResult:
        """One step: film solves and 3D solves until the correction settles."""
        u_scale = self.comm.allreduce(float(np.dot(self.lumped_mass[: self.n_owned],
                                                   u_n[: self.n_owned])), op=MPI.SUM) / self.area
        first = np.where(prediction > 0.2 * u_n, prediction, u_n)
        self.correction.x.array[:] = self._saved_correction
        return self._coupled(lambda guess: self.solve(t, a0, history, u_scale, guess,
                                                      self._saved[3]), u_scale, first)

    def _coupled(self, film_solve, u_scale: float, guess: np.ndarray) -> SolveResult:
        """Fixed-point iterations on the correction, accelerated by interface quasi-Newton with
        least squares (IQN-ILS, Degroote et al. 2009): from the pairs (correction c_i, target
        F(c_i)) of this step the secant model of the residual ``r = F(c) - c`` gives the next
        correction ``F(c_k) + W alpha``, ``alpha`` the least-squares solution of ``V alpha =
        -r_k`` (V, W the differences of the residuals and of the targets). Unlike a scalar
        relaxation it can converge where the map amplifies one mode and damps another (the
        friction's shear through a stiff contact: the leading edge pressed down carries more
        contact, hence more shear). The first update is relaxed by ``FIRST_RELAXATION``. A film solve that fails on
        a correction is retried from the last converged one, half as far, up to
        ``MAX_BACKOFFS`` times."""
        correction = self.correction.x.array.copy()
        snes = ksp = backoffs = 0
        converged = None  # (correction, film state) of the last converged film solve
        residuals, targets = [], []
        change = math.inf
        for k in range(1, MAX_COUPLING_ITERATIONS + 1):
            self.correction.x.array[:] = correction
            result = film_solve(guess)
            snes += result.snes_iterations
            ksp += result.ksp_iterations
            if not result.converged:
                if converged is None or backoffs == MAX_BACKOFFS:
                    return SolveResult(False, result.reason, snes, ksp, result.residual)
                backoffs += 1
                previous, state = converged
                self._set_film_state(state)
                correction = previous + 0.5 * (correction - previous)
                continue
            converged = (correction.copy(), self._film_state())
            guess = self.separation_nodes.copy()
            sigma = self.normal_stress()
            target = (self.face_deflection(sigma, self.tangential_stress())
                      - self._layer_compliance * sigma)
            residual = target - correction
            change = self._rms(residual) / u_scale
            if change < self.coupling_tolerance:
                self.coupling_iterations += k
                self.max_coupling_iterations = max(self.max_coupling_iterations, k)
                self.coupling_backoffs += backoffs
                self.last_coupling = (k, change)
                return SolveResult(True, result.reason, snes, ksp, result.residual)
            residuals.append(residual)
            targets.append(target)
            if len(residuals) == 1:
                correction = correction + FIRST_RELAXATION * residual
                continue
            V = np.column_stack([residuals[-1] - r for r in residuals[:-1]])
            W = np.column_stack([targets[-1] - t for t in targets[:-1]])
            alpha = self._least_squares(V, -residual)
            correction = target + W @ alpha
        return SolveResult(False, -200, snes, ksp, change)

    def _least_squares(self, V: np.ndarray, b: np.ndarray) -> np.ndarray:
        """argmin |V alpha - b| over the owned nodes (lumped-mass weighted), in parallel: the
        small normal equations, solved with a cut-off of the tiny singular values."""
        m = self.lumped_mass[: self.n_owned, None]
        Vo = V[: self.n_owned]
        gram = self.comm.allreduce(Vo.T @ (m * Vo), op=MPI.SUM)
        rhs = self.comm.allreduce(Vo.T @ (m[:, 0] * b[: self.n_owned]), op=MPI.SUM)
        return np.linalg.lstsq(gram, rhs, rcond=1e-12)[0]

    def _film_state(self) -> tuple:
        """The film's unknowns (nodal arrays), to restart a failed solve from."""
        return tuple(f.x.array.copy() for f in self._film_unknowns())

    def _set_film_state(self, state: tuple) -> None:
        for f, values in zip(self._film_unknowns(), state):
            f.x.array[:] = values

    def _film_unknowns(self) -> list:
        extra = ([self.B] if self.free_tilt is not None else []) + (
            [self.cavitation.theta] if self.cavitation is not None else [])
        return [self.P, self.W, self.G] + extra

    def save(self) -> None:
        super().save()
        self._saved_correction = self.correction.x.array.copy()

    def restore(self) -> None:
        super().restore()
        self.correction.x.array[:] = self._saved_correction

    # --- what the writer reports --------------------------------------------------------------
    def fields(self, level) -> dict:
        """The film's fields (``field_spaces``) and the body's (``body_field_spaces``)."""
        return super().fields(level) | {"face_deflection": self._face,
                                        "displacement": self.body.u}

    def field_spaces(self) -> dict:
        return super().field_spaces() | {"face_deflection": self.Vu}

    def body_field_spaces(self) -> dict:
        """The 3D body's snapshot fields (``body.bp``): its P2 displacement, m, relative to
        the plate (the plate's own vertical motion, the separation's uniform part, not in
        it), of the last 3D solve of the step."""
        return {"displacement": self.body.V}

    def line_samples(self, points: np.ndarray) -> dict | None:
        """``centre_line.csv``'s columns at ``points`` on the film (rank 0; None elsewhere):
        the separation u and the lower face's upward deflection w[sigma] (``face_deflection``,
        the body's, interpolated onto the film), m. NaN off the film."""
        u = self.sample_function(self.u_field, points)
        w = self.sample_function(self._face, points)
        return None if u is None else {"separation_m": u, "face_deflection_m": w}

    def facts(self) -> dict:
        """The compliant facts plus the coupling's iterations and the body's size."""
        return super().facts() | {"elastic": {
            "body_dofs": self.body.dofs, "coupling_iterations": self.coupling_iterations,
            "max_coupling_iterations": self.max_coupling_iterations,
            "elastic_solves": self.coupling_solves, "coupling_backoffs": self.coupling_backoffs,
            "coupling_tolerance": self.coupling_tolerance,
            "body_fields": "body" + (".bp" if dolfinx.has_adios2 else ".xdmf"),
            "centre_line_csv": "centre_line.csv"}}

    def close(self) -> None:
        super().close()
        self.body.close()
