"""The film equation as terms: every film method (rigid transient, reduced, compliant) builds
its film rows from the functions here, and nowhere else writes the film's physics.

The film between a block and the substrate, gap ``h = u + d(x)`` (m: separation u plus the
channel depth d), conserves volume::

    dh/dt + div q = 0 on the pad,     p = 0 on the drained facets,

with the volume flux ``q`` (m^2/s) the sum of flux terms: the Poiseuille flux
``q = -k(h) grad p`` with the conductance ``k(h) = h^3 phi_p / (12 eta)`` (or a non-Newtonian
law's, below), and the Couette flux under sliding. The weak form
in log time (``tau = ln t``, so ``dh/dtau = t dh/dt``), tested with ``v`` and multiplied by
``t``, is::

    storage(dh/dtau, v) + t * transport(q, v),   transport(q, v) = -q . grad v

and a block model integrates it with its own measure: the lumped (vertex) one of ``LUMPED``
when the gap is a nodal field, so the mass is lumped. The block models
(``treadsim/solvers/blocks.py``) add their own rows (force balance, layer balance).

The Couette flux of a sliding substrate (issue 14, docs/sliding.md) is such a term:
``couette_flux(film, velocity, start) = (U/2) h e_x`` with ``U = velocity`` once the block's
time passes ``sliding.start`` (0 before; a UFL conditional on the time Constant, so the steps
only have to hit ``start``). ``flux_terms`` adds it when the sliding effect is ``couette``.
Where to add another flow term: one function here with the signature of a flux term,
``(film: FilmFields, ...) -> UFL vector`` (m^2/s), one effect rule in ``treadsim/effects.py``
that decides when it is on, one scene field for its parameter, and one line in
``flux_terms``. Every block model sums ``flux_terms`` into its film rows; nothing else changes.

Fluid laws (issue 15, docs/rheology.md): ``rheology_flux(film, law, gradient_floor)``
replaces ``poiseuille_flux`` in ``flux_terms`` when the ``rheology`` effect is a power law or
Herschel-Bulkley (``physics/rheology.py`` holds the law and its exact slot flux). The reduced
method (``treadsim/solvers/reduced.py``) relies on the flux being linear in p with the
conductance ``k``; a non-Newtonian film makes ``method_effect`` choose the full method. Under
sliding a non-Newtonian film's pressure and Couette flow are coupled in one profile:
``coupled_flux`` (in place of both terms) with its ``SlidingSlot``, the law at the Newton
iterate, which the block model updates before each residual and whose wall stress
``drag_stress`` takes (docs/rheology.md, "Under sliding"); ``drag_stress`` is the drag per
area.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import ufl
import ufl.algorithms

from .rheology import sliding_slot

LUMPED = {"quadrature_rule": "vertex", "quadrature_degree": 1}
"""Metadata of the vertex quadrature: nodal values are exact and the mass matrix lumped."""


@dataclass
class FilmFields:
    """What a flux term may read, as UFL expressions of the block model's unknowns.

    Attributes:
        gap: h = u + d, m.
        pressure: fluid pressure p, Pa.
        flow_factor: pressure flow factor phi_p (at the Newton iterate), dimensionless.
        viscosity: eta, Pa s.
        time: the time of the level being solved, s (a dolfinx Constant).
        fraction: the fluid fraction theta (mass-conserving cavitation, a P1 field with
            0 < theta <= 1); None: a full film, theta = 1.
        streamwise_size: each cell's extent along x, m (a DG0 field), for the upwinding of
            theta in the Couette flux; used only with ``fraction``.
        regularization: a multiplier of a non-Newtonian law's gradient floor (a dolfinx
            Constant, 1 in the answers; the block model raises it to continue a failed
            solve); None: 1.
    """

    gap: object
    pressure: object
    flow_factor: object
    viscosity: float
    time: object = None
    fraction: object = None
    streamwise_size: object = None
    regularization: object = None
    slot: object = None
    """The ``SlidingSlot`` of a sliding non-Newtonian film, set by its flux term
    (``coupled_flux``); the block model updates it at each Newton iterate and takes its
    drag (``drag_stress``). None: no such film."""


FluxTerm = Callable[[FilmFields], object]
"""A flux term: the volume flux of one mechanism (m^2/s, a UFL vector) from ``FilmFields``."""


def conductance(gap, flow_factor, viscosity):
    """Poiseuille conductance ``k = h^3 phi_p / (12 eta)``, m^3/(Pa s).

    Works on floats, numpy arrays and UFL expressions alike.
    """
    return gap ** 3 * flow_factor / (12.0 * viscosity)


def conductance_ratio(separation, depth):
    """``k(u + d) / k(u)`` at a common flow factor and viscosity: ``((u + d) / u)^3``.

    The reduced method scales the conductance by the blocks' ``k(u)`` (the flow factor of
    the mean separation is common to the whole film); numpy arrays or floats.
    """
    return ((separation + depth) / separation) ** 3


def poiseuille_flux(film: FilmFields):
    """Pressure-driven flux ``q = -k(h) grad p``, m^2/s."""
    return -conductance(film.gap, film.flow_factor, film.viscosity) * ufl.grad(film.pressure)


def rheology_flux(film: FilmFields, law, gradient_floor: float):
    """Pressure-driven flux of a non-Newtonian film, ``q = -phi_p k(h, |grad p|) grad p``,
    m^2/s: the exact slot flux of ``law`` (a ``physics.rheology.FlowLaw``: power law or
    Herschel-Bulkley), regularized as ``FlowLaw.regularized_conductance`` says with the
    gradient floor ``gradient_floor`` (Pa/m). It replaces ``poiseuille_flux``; the flow
    factor multiplies it as it does the Newtonian flux (an assumption: docs/rheology.md)."""
    grad_p = ufl.grad(film.pressure)
    floor = gradient_floor if film.regularization is None \
        else gradient_floor * film.regularization
    k = law.regularized_conductance(film.gap, ufl.inner(grad_p, grad_p), floor)
    return -film.flow_factor * k * grad_p


def drag_stress(law, speed, gap, pressure, fraction=1.0, slot=None):
    """The film's shear stress on the substrate along +x (Pa; UFL): ``fraction tau(U/h) +
    (h/2) dp/dx``, the Couette stress of ``law`` (``physics.rheology.FlowLaw``: ``eta U/h``
    for a Newtonian film) at the substrate's ``speed`` (m/s) over the gap (m), plus the
    pressure flow's wall stress; its integral is the drag on the substrate, the block's
    whole horizontal fluid force (docs/sliding.md). That sum is exact for a Newtonian film
    and at rest; a sliding non-Newtonian film's ``slot`` (``FilmFields.slot``) gives its
    coupled wall stress ``-tau_0 . e_x`` instead, once sliding has started (docs/rheology.md)."""
    resting = fraction * law.shear_stress(speed / gap) + 0.5 * gap * pressure.dx(0)
    return resting if slot is None else slot.drag(resting)


class SlidingSlot:
    """The coupled slot law of a sliding non-Newtonian film (``physics.rheology.sliding_slot``)
    at the Newton iterate, on a DG1 space of the pad: at each cell's vertices (the points of
    the film's vertex quadrature ``LUMPED``) the flux ``q*``, the drag ``D* = -tau_0 . e_x``
    and their derivatives in ``grad p`` and ``h`` at the iterate's ``G*``, ``h*``; the film's
    flux and drag are their linearizations ``q* + dq/dG (G - G*) + dq/dh (h - h*)``, which at
    the quadrature points of the iterate are the law itself (``G = G*``, ``h = h*``), so the
    residual is the law and the Jacobian exact. (At one point per cell, continued linearly in
    the gap, the Jacobian missed ``(h - h*) d(dq/dh)``: at the centroid it gave a 3 kPa
    stalled paste a drag of -16 N against the law's +3.8 N (a negative friction), and Newton's
    steps on a K = 1 Pa s^n mud found no decrease where the gap varies across a cell and the
    law's flux turns; at the vertex mean the continuation sums to zero but not under the
    flow factor phi_p(u) of the vertices, and the line search on that mud still failed.)

    Args:
        film: the block's ``FilmFields``.  law: the ``FlowLaw``.
        velocity: the substrate's speed along +x, m/s.  start: ``sliding.start``, s.
    """

    def __init__(self, film: FilmFields, law, velocity: float, start: float):
        from treadsim.fem import dolfinx

        mesh = next(c for c in ufl.algorithms.extract_coefficients(film.pressure)
                    if hasattr(c, "function_space")).function_space.mesh
        self.law, self.velocity, self.start, self.time = law, float(velocity), float(start), \
            film.time
        Q = dolfinx.fem.functionspace(mesh, ("DG", 1))  # dofs at the vertices of each cell
        names = ("gx", "gy", "h", "qx", "qy", "qxgx", "qxgy", "qygx", "qygy", "qxh", "qyh",
                 "d", "dgx", "dgy", "dh", "tx", "ty")
        self.fields = {n: dolfinx.fem.Function(Q, name=f"slot_{n}") for n in names}
        f = self.fields
        gradient = ufl.grad(film.pressure)
        self._points = dolfinx.fem.Expression(
            ufl.as_vector([film.gap, gradient[0], gradient[1]]),
            Q.element.interpolation_points)
        cells = mesh.topology.index_map(mesh.topology.dim)
        self._cells = np.arange(cells.size_local + cells.num_ghosts, dtype=np.int32)
        self._dofs = Q.dofmap.list[self._cells].ravel()
        self._mesh = mesh
        self._warm = False
        dG = gradient - ufl.as_vector([f["gx"], f["gy"]])
        dh = film.gap - f["h"]
        self.flux = (ufl.as_vector([f["qx"], f["qy"]])
                     + ufl.dot(ufl.as_matrix([[f["qxgx"], f["qxgy"]], [f["qygx"], f["qygy"]]]),
                               dG)
                     + ufl.as_vector([f["qxh"], f["qyh"]]) * dh)
        self.drag_linear = f["d"] + ufl.dot(ufl.as_vector([f["dgx"], f["dgy"]]), dG) \
            + f["dh"] * dh
        self.on = sliding_speed(film.time, 1.0, start)

    def sliding(self) -> bool:
        """Whether the level being solved slides (its time past ``start``)."""
        return float(self.time.value) > self.start

    def update(self) -> None:
        """The law at the iterate's gap and gradient (nothing while the block waits)."""
        if not self.sliding():
            return
        values = self._points.eval(self._mesh, self._cells).reshape(-1, 3)
        gap, gradient = values[:, 0], values[:, 1:]
        velocity = np.zeros_like(gradient)
        velocity[:, 0] = self.velocity
        f = self.fields
        guess = (np.stack([f["tx"].x.array[self._dofs], f["ty"].x.array[self._dofs]], axis=1)
                 if self._warm else None)
        slot = sliding_slot(self.law, gap, gradient, velocity, guess)
        self._warm = True
        columns = {"gx": gradient[:, 0], "gy": gradient[:, 1], "h": gap,
                   "qx": slot.flux[:, 0], "qy": slot.flux[:, 1],
                   "qxgx": slot.flux_gradient[:, 0, 0], "qxgy": slot.flux_gradient[:, 0, 1],
                   "qygx": slot.flux_gradient[:, 1, 0], "qygy": slot.flux_gradient[:, 1, 1],
                   "qxh": slot.flux_gap[:, 0], "qyh": slot.flux_gap[:, 1],
                   "d": -slot.wall_stress[:, 0], "dgx": -slot.stress_gradient[:, 0, 0],
                   "dgy": -slot.stress_gradient[:, 0, 1], "dh": -slot.stress_gap[:, 0],
                   "tx": slot.wall_stress[:, 0], "ty": slot.wall_stress[:, 1]}
        for name, column in columns.items():
            f[name].x.array[self._dofs] = column

    def drag(self, resting):
        """The drag per area along +x (Pa): the coupled ``-tau_0 . e_x`` while sliding,
        ``resting`` (the waiting film's) before."""
        return self.on * self.drag_linear + (1.0 - self.on) * resting


def coupled_flux(film: FilmFields, law, gradient_floor: float, velocity: float, start: float):
    """Flux of a sliding non-Newtonian film, m^2/s: before ``start`` (s) the law's slot flux
    (``rheology_flux``), then the coupled slot law of ``SlidingSlot`` (pressure and Couette
    flow in one profile): ``q = (U/2) h e_x + phi_p (q_slot - (U/2) h e_x)``, the flow factor
    on the part beyond the Couette flux as on the decoupled pressure flux (docs/rheology.md).
    Sets ``film.slot``, which the block model updates at each Newton iterate."""
    slot = film.slot = SlidingSlot(film, law, velocity, start)
    couette = 0.5 * velocity * film.gap * ufl.as_vector((1.0, 0.0))
    sliding = couette + film.flow_factor * (slot.flux - couette)
    return slot.on * sliding + (1.0 - slot.on) * rheology_flux(film, law, gradient_floor)


def sliding_speed(time, velocity: float, start: float):
    """The substrate speed along +x at ``time`` (s, UFL or float): ``velocity`` (m/s) once
    ``time > start`` (s), else 0."""
    if isinstance(time, (int, float)):
        return velocity if time > start else 0.0
    return ufl.conditional(ufl.gt(time, start), velocity, 0.0)


def couette_flux(film: FilmFields, velocity: float, start: float):
    """Couette flux of the substrate sliding along +x under the block, ``(U/2) h e_x``, m^2/s.

    On a rough film this is the mean-gap form (the Patir-Cheng shear flow factor is left
    out: docs/sliding.md). With the fluid fraction theta = 1 (no cavitation) and a rigid
    block the flux is known at each time (h does not depend on p): it needs no upwinding.
    With a fluid fraction (mass-conserving cavitation) the flux carries ``theta h`` and
    theta is upwinded by the streamline diffusion ``(|U|/2) h (dx_e/2) dtheta/dx`` (``dx_e``
    the cell's extent along x): on a uniform 1D mesh the first-order upwind flux exactly, and
    zero in the full film (theta = 1).
    """
    speed = sliding_speed(film.time, velocity, start)
    if film.fraction is None:
        return 0.5 * speed * film.gap * ufl.as_vector((1.0, 0.0))
    theta = film.fraction
    upwind = 0.25 * abs(speed) * film.gap * film.streamwise_size * theta.dx(0)
    return (0.5 * speed * film.gap * theta - upwind) * ufl.as_vector((1.0, 0.0))


def flux_terms(scene=None, effects=None) -> list[FluxTerm]:
    """The flux terms of a scene's film, from its resolved effects: Poiseuille (or, when
    ``effects["rheology"]`` is not ``newtonian``, the law's ``rheology_flux``), plus Couette
    when ``effects["sliding"]`` is ``couette``; a non-Newtonian film under sliding has the one
    term ``coupled_flux``."""
    rheology = (effects or {}).get("rheology", {})
    sliding = effects and effects.get("sliding", {}).get("choice") == "couette"
    if rheology.get("choice", "newtonian") == "newtonian":
        terms = [poiseuille_flux]
    else:
        from .rheology import flow_law

        law, floor = flow_law(scene.fluid), rheology["numbers"]["gradient_floor_pa_m"]
        if sliding:  # the sliding shear and the pressure flow in one profile
            return [functools.partial(coupled_flux, law=law, gradient_floor=floor,
                                      velocity=scene.sliding.velocity,
                                      start=scene.sliding.start)]
        terms = [functools.partial(rheology_flux, law=law, gradient_floor=floor)]
    if sliding:
        terms.append(functools.partial(couette_flux, velocity=scene.sliding.velocity,
                                       start=scene.sliding.start))
    return terms


def normal_stress(contact, separation, interface=None):
    """The film's normal stress on the structure beside the fluid pressure (Pa, UFL): the
    asperities' ``contact`` (the block model's p_cont, linearized at the Newton iterate) plus a
    disjoining film's ``Pi(separation)`` (``physics.interface``: exact in UFL, so its Jacobian
    is UFL's derivative); ``contact`` alone without an ``interface``. Every structure's
    balance rows take it; the asperities' friction takes ``contact`` alone."""
    return contact if interface is None else contact + interface.pressure(separation)


def complementarity(pressure, cavitation_pressure, pressure_scale, fraction):
    """The JFO / Elrod-Adams condition as one row per vertex, ``min(pi, 1 - theta)`` with
    ``pi = (p - p_cav) / pressure_scale`` (dimensionless): zero exactly when ``p >= p_cav``,
    ``theta <= 1`` and ``(p - p_cav)(1 - theta) = 0``. Integrated with the vertex quadrature
    ``LUMPED`` it pairs the nodal values; its UFL derivative is the active-set
    (semismooth Newton) Jacobian (docs/sliding.md)."""
    pi = (pressure - cavitation_pressure) / pressure_scale
    return ufl.conditional(ufl.lt(pi, 1.0 - fraction), pi, 1.0 - fraction)


def storage(rate, test):
    """Storage term of the film rows: ``(dh/dtau) v`` (m per unit log time times the test)."""
    return rate * test


def transport(fluxes: Sequence[object], test):
    """Transport term of the film rows: ``-(sum of fluxes) . grad v`` (integration by parts
    of ``div q v``; the drained facets carry ``p = 0``, the others no flux)."""
    return -ufl.inner(sum(fluxes[1:], fluxes[0]), ufl.grad(test))


def drain_condition(pad, V):
    """The drained facets' ``p = 0`` on the pressure space ``V``: ``(bc, dofs)``.

    Raises:
        UserError: the pad has no drained facet (the fluid could not leave).
    """
    from treadsim.fem import MPI, PETSc, dolfinx

    from ..errors import UserError

    mesh = pad.mesh
    fdim = mesh.topology.dim - 1
    mesh.topology.create_connectivity(fdim, mesh.topology.dim)
    facets = pad.facet_tags.indices[np.isin(pad.facet_tags.values, pad.drain_tags())]
    dofs = dolfinx.fem.locate_dofs_topological(V, fdim, facets)
    if mesh.comm.allreduce(len(dofs), op=MPI.SUM) == 0:
        raise UserError("the pad has no drained boundary (no 'rim' or 'drain_*' facets): "
                        "the fluid cannot leave; drain a side or a channel level")
    return dolfinx.fem.dirichletbc(PETSc.ScalarType(0.0), dofs, V), dofs


def channel_depth(pad):
    """d(x) as a DG0 field from the pad's cell tags, m (0 where a tag has no depth)."""
    from treadsim.fem import dolfinx

    Q = dolfinx.fem.functionspace(pad.mesh, ("DG", 0))
    d = dolfinx.fem.Function(Q, name="channel_depth")
    tags = pad.cell_tags
    for tag, depth in pad.depth.items():
        d.x.array[Q.dofmap.list[tags.indices[tags.values == tag]].ravel()] = depth
    d.x.scatter_forward()
    return d
