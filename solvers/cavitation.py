"""Mass-conserving cavitation (JFO / Elrod-Adams, docs/sliding.md) as a part of a film problem.

The part owns the fluid fraction theta (a P1 field, its own space object so that the pressure's
drain condition stays off it), the nodal BDF history of the stored fluid ``theta h``
(``blocks.FRACTION_LEVELS``), the complementarity rows ``min(pi, 1 - theta)`` per vertex with
``pi = (p - p_cav) / p0`` (theta = 1 on the drains: they are flooded), and what it reports: the
fluid volume ``int theta h dA`` and the cavitated area. A block model (the rigid plate, the
Winkler layer, the 3D body) adds it to its unknowns and rows: its film rows store
``stored(...)`` in place of ``dh/dtau``, the Couette flux carries ``theta h`` through
``FilmFields.fraction`` (``physics.film.couette_flux``), and it calls ``history`` before each
solve and ``accept`` / ``restore`` with its own save and restore. Checkpoints keep the part's
attributes as the block's (``treadsim/checkpoint.py``: a ``PART``).
"""

from __future__ import annotations

import contextlib

from treadsim.fem import dolfinx, PETSc  # noqa: F401 - import order (treadsim.fem)

import ufl  # noqa: E402

from treadsim.physics.film import LUMPED, complementarity, drain_condition  # noqa: E402

from .blocks import CAVITATED, fraction_accept, fraction_rest, fraction_start  # noqa: E402

FULL_FILM_PRESSURE = -1e30
"""p_cav (Pa) that makes every pressure admissible: the full film (theta = 1)."""


class Cavitation:
    """The fluid fraction theta and its rows on a pad (see the module docstring).

    Args:
        pad: the ``PadMesh``.  cavitation_pressure: p_cav, Pa (gauge).
        pressure_scale: p0, Pa (the scale of ``pi``).
    """

    PART = True
    """Marks a part whose attributes a checkpoint keeps with its block's."""

    def __init__(self, pad, cavitation_pressure: float, pressure_scale: float):
        mesh = pad.mesh
        self.cavitation_pressure, self.p0 = float(cavitation_pressure), float(pressure_scale)
        self.V = dolfinx.fem.functionspace(mesh, ("Lagrange", 1))
        self.theta = dolfinx.fem.Function(self.V, name="theta")
        self.theta.x.array[:] = 1.0
        # theta's BDF history: sum_k c_k theta_k and sum_k c_k theta_k gap_k / u_s (k >= 1)
        self.rest = dolfinx.fem.Function(self.V)
        self.gap_rest = dolfinx.fem.Function(self.V)
        self.flooded = dolfinx.fem.Function(self.V)  # 1 on the drains, else 0
        self.flooded.x.array[drain_condition(pad, self.V)[1]] = 1.0
        self.flooded.x.scatter_forward()
        self.p_cav = dolfinx.fem.Constant(mesh, PETSc.ScalarType(cavitation_pressure))
        self.levels = fraction_start()
        self.saved = self.theta.x.array.copy()
        self._dxv = ufl.Measure("dx", domain=mesh, subdomain_data=pad.cell_tags,
                                metadata=LUMPED)

    def stored(self, gap, known, u_s, lead=1.0, trail=1.0):
        """The film rows' storage in place of ``dh/dtau`` (per ``a0 u_s``, as the block scales
        its rows): ``lead theta gap / u_s + trail (sum_k c_k theta_k known_k / u_s + ...)``
        with ``known`` the gap's part that does not move (shape and channels, m): ``lead`` and
        ``trail`` carry the block's scaling (the rigid plate's rows per ``a0``: 1 and 1/a0;
        the layer's: a0 and 1)."""
        return (lead * self.theta * gap / u_s
                + trail * (self.rest * known / u_s + self.gap_rest))

    def rows(self, pressure, weight, test, scale):
        """The complementarity rows (UFL, lumped) ``weight min(pi, 1 - theta) test scale``,
        theta = 1 on the drains: ``weight`` matches the film rows' (so the SNES's norm sees
        both), ``scale`` is the block's row scaling (1 / A_blocks)."""
        pair = complementarity(pressure, self.p_cav, self.p0, self.theta)
        rows = (1.0 - self.flooded) * pair + self.flooded * (1.0 - self.theta)
        return weight * rows * test * scale * self._dxv

    def report(self, gap) -> None:
        """The forms of what it reports, for the block's film gap ``gap`` (m, UFL)."""
        self._fluid = dolfinx.fem.form(self.theta * gap * self._dxv)
        self._cavitated = dolfinx.fem.form(
            ufl.conditional(ufl.lt(self.theta, 1.0 - CAVITATED), 1.0, 0.0) * self._dxv)

    def fluid_volume(self, integral_form) -> float:
        """int theta h dA (lumped: the film rows' own storage), m^3; ``integral_form`` sums a
        compiled form over the ranks."""
        return integral_form(self._fluid)

    def cavitated_area(self, integral_form) -> float:
        """The area where theta < 1 (vertex by vertex), m^2."""
        return integral_form(self._cavitated)

    def history(self, t: float, a0: float, gap_before, u_s: float) -> None:
        """theta's BDF history for the step to ``t`` (s), BDF weight ``a0``; a single solve
        (no level yet) starts from the current theta at ``gap_before`` (m above the part that
        does not move)."""
        rest, gap_rest = fraction_rest(self.levels, t, a0, self.theta.x.array, gap_before)
        self.rest.x.array[:] = rest
        self.gap_rest.x.array[:] = gap_rest / u_s

    def start(self, t0: float, gap) -> None:
        """A flooded film at ``t0`` (s) with ``gap`` (m), its first level (accepted next)."""
        self.theta.x.array[:] = 1.0
        self.levels = fraction_start(t0, gap)

    def accept(self, t: float, gap) -> None:
        """Keep theta of the level accepted at ``t`` (s) with ``gap`` (m)."""
        self.saved = self.theta.x.array.copy()
        self.levels = fraction_accept(self.levels, t, self.saved, gap)

    def restore(self) -> None:
        """theta of the last accepted level (a rejected attempt)."""
        self.theta.x.array[:] = self.saved

    @contextlib.contextmanager
    def full_film(self):
        """p_cav out of reach while inside: the solve is the full film's (theta = 1)."""
        self.p_cav.value = FULL_FILM_PRESSURE
        try:
            yield
        finally:
            self.p_cav.value = self.cavitation_pressure
