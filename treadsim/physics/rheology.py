"""Flow laws of the film's fluid: Newtonian, power law and Herschel-Bulkley (docs/rheology.md).

A law gives the shear stress of simple shear, ``tau(gdot) = tau_y + K gdot^n`` for
``gdot > 0`` (Pa; Newtonian: ``tau_y = 0``, ``n = 1``, ``K = eta``; power law: ``tau_y = 0``;
Bingham: ``n = 1``, ``K = mu_p``), and the exact flux of a slot of height ``h`` (m) under a
pressure gradient of magnitude ``G`` (Pa/m), per unit width (m^2/s), in factored form::

    q(G, h) = k_pl(G, h) G F(a),   a = tau_y / tau_w = 2 tau_y / (G h),
    k_pl = (2n/(2n+1)) (h/2)^(2+1/n) K^(-1/n) G^(1/n - 1)      (the power-law conductance),
    F(a) = (1 - a)_+^(1 + 1/n) (1 + a / (1 + 1/n))              (1 without a yield stress),

which is the power law's ``q = (2n/(2n+1)) (h/2)^(2+1/n) (G/K)^(1/n)`` at ``a = 0`` and
Buckingham-Reiner's ``q = G h^3 (1 - a)^2 (2 + a) / (24 mu_p)`` at ``n = 1``; no flow for
``a >= 1`` (the wall stress ``G h / 2`` below the yield stress). The derivation is in
docs/rheology.md. Every method works on floats, numpy arrays and UFL expressions alike
(``_positive`` picks the backend), so the film terms (``physics/film.py``) and the closed
forms share one formula.

``FlowLaw.regularized_conductance`` is what the film solves with: the gradient floored at
``G_floor`` (only where ``G -> 0`` makes ``G^(1/n - 1)`` singular or zero), and below yield a
leak ``delta k_pl(G_y, h)`` (the law's conductance at the yield gradient ``G_y = 2 tau_y/h``,
scaled by ``delta``) so that an unyielded film has a pressure at all.

``sliding_slot`` is the slot with one wall sliding: pressure and Couette flow in one velocity
profile, the wall stress a root of the no-slip condition (no regularization), with the
derivatives the film's Newton iteration needs (docs/rheology.md, "Under sliding").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np

NEWTONIAN, POWER_LAW, HERSCHEL_BULKLEY = "newtonian", "power-law", "herschel-bulkley"
"""The laws of the scene's ``fluid.model`` (``treadsim.scene.FLUID_MODELS``, the schema)."""


def _positive(x):
    """max(x, 0) of a float, an array or a UFL expression."""
    if isinstance(x, (int, float, np.ndarray, np.floating)):
        return np.maximum(x, 0.0)
    import ufl

    return ufl.max_value(x, 0.0)


def _step(x):
    """1 where x > 0, else 0 (float, array or UFL)."""
    if isinstance(x, (int, float, np.ndarray, np.floating)):
        return np.where(np.asarray(x) > 0, 1.0, 0.0)
    import ufl

    return ufl.conditional(ufl.gt(x, 0.0), 1.0, 0.0)


class FlowLaw(Protocol):
    """The interface a film takes of its fluid (``physics.film``: the slot flux, the drag;
    ``treadsim.effects``: the estimates and the reason): Newtonian, power law and
    Herschel-Bulkley implement it. Every method works on floats, numpy arrays and UFL.

    Attributes:
        model: ``fluid.model``.  linear: whether the flux is linear in the pressure gradient.
        consistency: K, Pa s^n (eta of a Newtonian fluid).  flow_index: n.
        yield_stress: tau_y, Pa (0 without one).
        regularization: delta, the floor of the gradient over its scale and the leak of an
            unyielded film (0 for a Newtonian fluid, which needs neither).
    """

    model: str
    linear: bool
    consistency: float
    flow_index: float
    yield_stress: float
    regularization: float

    def shear_stress(self, rate):
        """tau(gdot) of simple shear at ``rate >= 0`` (1/s), Pa."""

    def slot_flux(self, gap, gradient):
        """The exact flux of a slot, ``q(G, h)``, m^2/s."""

    def regularized_conductance(self, gap, gradient_squared, gradient_floor: float):
        """The film's conductance ``q / G``, m^3/(Pa s), floored and leaking below yield."""

    def yield_gradient(self, gap):
        """The gradient (Pa/m) at which the slot yields at its walls (0 without a yield)."""

    def apparent_viscosity(self, rate: float) -> float:
        """tau(gdot) / gdot, Pa s."""

    def describe(self) -> str:
        """The law in words, with its parameters (the rheology effect's reason)."""


class _Slot:
    """The slot flux of ``tau = tau_y + K gdot^n`` in factored form (the module docstring),
    shared by the laws below, which say what K, n, tau_y and delta are."""

    model: ClassVar[str]
    yield_stress: float = 0.0
    regularization: float = 0.0

    @property
    def linear(self) -> bool:
        return False

    def shear_stress(self, rate):
        """tau(gdot) of simple shear at the shear rate ``rate >= 0`` (1/s), Pa; 0 at rest."""
        viscous = self.consistency * rate ** self.flow_index
        if self.yield_stress == 0.0:
            return viscous
        return self.yield_stress * _step(rate) + viscous

    def yield_gradient(self, gap):
        """G_y = 2 tau_y / h: the pressure gradient (Pa/m) at which a slot of height ``gap``
        (m) yields at its walls."""
        return 2.0 * self.yield_stress / gap

    def power_law_conductance(self, gap, gradient):
        """k_pl = (2n/(2n+1)) (h/2)^(2+1/n) K^(-1/n) G^(1/n-1), m^3/(Pa s) at ``gradient``
        G > 0 (Pa/m): the slot's flux over G without the yield stress."""
        n = self.flow_index
        m = 1.0 / n
        return (2.0 * n / (2.0 * n + 1.0)) * (0.5 * gap) ** (2.0 + m) \
            * self.consistency ** (-m) * gradient ** (m - 1.0)

    def yield_factor(self, gap, gradient):
        """F(a) = (1 - a)_+^(1+1/n) (1 + a/(1+1/n)), a = G_y / G: the share of the power-law
        flux left by the plug (1 without a yield stress, 0 for a >= 1)."""
        if self.yield_stress == 0.0:
            return 1.0
        m = 1.0 / self.flow_index
        a = self.yield_gradient(gap) / gradient
        return _positive(1.0 - a) ** (1.0 + m) * (1.0 + a / (1.0 + m))

    def slot_flux(self, gap, gradient):
        """Exact flux magnitude of a slot, ``q(G, h)``, m^2/s (numpy; ``gradient`` > 0)."""
        return self.power_law_conductance(gap, gradient) * gradient \
            * self.yield_factor(gap, gradient)

    def regularized_conductance(self, gap, gradient_squared, gradient_floor: float):
        """The film's conductance ``q / G`` (m^3/(Pa s)) with ``G_r = sqrt(G^2 + G_floor^2)``
        (``gradient_squared`` = G^2 in Pa^2/m^2, ``gradient_floor`` in Pa/m: the square, so
        that ``G = 0`` has a derivative) in place of ``G``, plus the leak
        ``delta k_pl(G_y)`` below yield (Herschel-Bulkley only)."""
        g_r = (gradient_squared + gradient_floor ** 2) ** 0.5
        k = self.power_law_conductance(gap, g_r) * self.yield_factor(gap, g_r)
        if self.yield_stress == 0.0:
            return k
        return k + self.regularization * self.power_law_conductance(
            gap, self.yield_gradient(gap))

    def apparent_viscosity(self, rate: float) -> float:
        """tau(gdot) / gdot at the shear rate ``rate`` > 0 (1/s), Pa s."""
        return float(self.shear_stress(rate)) / rate


@dataclass(frozen=True)
class Newtonian(_Slot):
    """``tau = eta gdot``: the flux ``-h^3 grad p / (12 eta)``, linear in p."""

    viscosity: float
    model: ClassVar[str] = NEWTONIAN
    flow_index: ClassVar[float] = 1.0

    @property
    def consistency(self) -> float:
        return self.viscosity

    @property
    def linear(self) -> bool:
        return True

    def describe(self) -> str:
        return f"Newtonian (eta = {self.viscosity:.3g} Pa s)"


@dataclass(frozen=True)
class PowerLaw(_Slot):
    """``tau = K gdot^n`` (``consistency`` K in Pa s^n, ``flow_index`` n, ``regularization``
    delta)."""

    consistency: float
    flow_index: float
    regularization: float = 0.0
    model: ClassVar[str] = POWER_LAW

    def describe(self) -> str:
        return f"power law (K = {self.consistency:.3g} Pa s^n, n = {self.flow_index:g})"


@dataclass(frozen=True)
class HerschelBulkley(_Slot):
    """``tau = tau_y + K gdot^n`` above the yield stress ``tau_y`` (Pa), at rest below it
    (Bingham at n = 1)."""

    consistency: float
    flow_index: float
    yield_stress: float
    regularization: float = 0.0
    model: ClassVar[str] = HERSCHEL_BULKLEY

    def describe(self) -> str:
        return (f"Herschel-Bulkley (K = {self.consistency:.3g} Pa s^n, n = "
                f"{self.flow_index:g}, tau_y = {self.yield_stress:.3g} Pa)")


FLOW_LAWS = {
    NEWTONIAN: lambda f: Newtonian(f.viscosity),
    POWER_LAW: lambda f: PowerLaw(f.consistency, f.flow_index, f.regularization),
    HERSCHEL_BULKLEY: lambda f: HerschelBulkley(f.consistency, f.flow_index, f.yield_stress,
                                                f.regularization),
}
"""``fluid.model`` -> the law of the scene's ``[fluid]`` table (the registry of laws)."""


def flow_law(fluid) -> FlowLaw:
    """The flow law of a scene's ``[fluid]`` table (``treadsim.scene.Fluid``)."""
    return FLOW_LAWS[fluid.model](fluid)


SLOT_NODES = 12
"""Gauss-Legendre nodes per piece of the gap in ``sliding_slot`` (the gap is cut where the
stress is least and where it crosses the yield stress, at most four pieces)."""
SLOT_TOLERANCE = 1e-12
"""``sliding_slot``'s Newton stops when the no-slip residual is below this times the
velocity scale ``|U| + h gdot(|G| h)`` (m/s)."""
SLOT_MAX_IT = 100
"""Newton iterations allowed to ``sliding_slot`` (damped on a convex potential: it converges
in a few from the decoupled guess or the last iterate)."""

_s, _w = np.polynomial.legendre.leggauss(SLOT_NODES)
_s, _w = 0.5 * (_s + 1.0), 0.5 * _w
# z = a + (b - a)(3 s^2 - 2 s^3): the nodes crowd both ends of a piece, where the shear rate
# has its power-law kinks ((|tau| - tau_y)^(1/n) at a yield point, |tau|^(1/n) at tau = 0)
_MAP, _DMAP = 3 * _s**2 - 2 * _s**3, 6 * _s * (1 - _s)


@dataclass(frozen=True)
class SlotFlow:
    """The sliding slot at N points (arrays; vectors in the film's plane, SI).

    Attributes:
        wall_stress: tau_0, (N, 2) Pa: the shear stress ``tau(0)`` on the moving wall (z = 0);
            the drag per area on the standing wall's block is ``-tau_0``.
        flux: q, (N, 2) m^2/s, per unit width.
        flux_gradient: dq/dG, (N, 2, 2) m^3/(Pa s).   flux_gap: dq/dh, (N, 2) m/s.
        stress_gradient: dtau_0/dG, (N, 2, 2) m.   stress_gap: dtau_0/dh, (N, 2) Pa/m.
        iterations: the Newton iterations the slowest point took.
    """

    wall_stress: np.ndarray
    flux: np.ndarray
    flux_gradient: np.ndarray
    flux_gap: np.ndarray
    stress_gradient: np.ndarray
    stress_gap: np.ndarray
    iterations: int


def _gap_nodes(law: FlowLaw, gap, wall, gradient):
    """Nodes z (N, P) m and weights (N, P) m of the gap ``[0, h]`` cut at the least stress and
    (with a yield stress) the yield crossings of ``tau(z) = tau_0 + G z``."""
    g2 = np.einsum("ij,ij->i", gradient, gradient)
    tg = np.einsum("ij,ij->i", wall, gradient)
    safe = np.where(g2 > 0, g2, 1.0)
    least = np.where(g2 > 0, -tg / safe, 0.0)
    zero = np.zeros_like(gap)
    if law.yield_stress == 0.0:
        cuts = [zero, least, gap]
    else:
        disc = tg**2 - g2 * (np.einsum("ij,ij->i", wall, wall) - law.yield_stress**2)
        root = np.where((g2 > 0) & (disc > 0), np.sqrt(np.maximum(disc, 0.0)) / safe, 0.0)
        cuts = [zero, least - root, least, least + root, gap]
    cuts = np.clip(np.stack(cuts, axis=1), 0.0, gap[:, None])
    a, length = cuts[:, :-1], np.diff(cuts, axis=1)
    z = (a[:, :, None] + length[:, :, None] * _MAP).reshape(len(gap), -1)
    w = (length[:, :, None] * (_DMAP * _w)).reshape(len(gap), -1)
    return z, w


def _slot_integrals(law: FlowLaw, gap, wall, gradient, potential_only: bool = False):
    """Over the gap, with the stress ``tau = tau_0 + G z``, the shear rate
    ``gdot(tau) = (tau/|tau|) ((|tau| - tau_y)_+ / K)^(1/n)`` (1/s) and its tangent
    ``d gdot/d tau = a tau tau^T + (g/|tau|) I`` (1/(Pa s)): ``int z^k gdot dz`` (k = 0, 1),
    ``int z^k d gdot/d tau dz`` (k = 0, 1, 2) and the potential ``int psi(|tau|) dz``
    (``psi = int_0^|tau| g``, whose gradient in tau is gdot), as a ``_Integrals``;
    ``potential_only``: the potential alone."""
    m, K = 1.0 / law.flow_index, law.consistency
    z, w = _gap_nodes(law, gap, wall, gradient)
    tx = wall[:, 0, None] + gradient[:, 0, None] * z
    ty = wall[:, 1, None] + gradient[:, 1, None] * z
    size = np.maximum(np.hypot(tx, ty), 1e-300)
    ratio = (np.maximum(size - law.yield_stress, 0.0) if law.yield_stress else size) / K
    g = ratio if m == 1.0 else ratio**m
    potential = K * g * ratio / (m + 1.0)
    if potential_only:
        return np.einsum("np,np->n", w, potential)
    over = g / size
    if m == 1.0:
        slope = np.where(ratio > 0, 1.0 / K, 0.0)
    else:
        slope = (m / K) * g / np.where(ratio > 0, ratio, 1.0)
    a = (slope - over) / size**2
    columns = np.empty((len(gap), 7, z.shape[1]))
    np.multiply(over, tx, out=columns[:, 0])
    np.multiply(over, ty, out=columns[:, 1])
    ax, ay = a * tx, a * ty
    np.multiply(ax, tx, out=columns[:, 2])
    np.multiply(ax, ty, out=columns[:, 3])
    np.multiply(ay, ty, out=columns[:, 4])
    columns[:, 5], columns[:, 6] = over, potential
    weights = np.empty((len(gap), 3, z.shape[1]))
    weights[:, 0] = w
    np.multiply(w, z, out=weights[:, 1])
    np.multiply(weights[:, 1], z, out=weights[:, 2])
    moments = np.einsum("njp,nkp->njk", weights, columns, optimize=True)  # int z^j (col k)
    rate = moments[:, :2, :2]  # [k, component]: int z^k gdot dz, k = 0, 1

    def tangent(k):
        xx, xy, yy, iso = (moments[:, k, c] for c in (2, 3, 4, 5))
        return np.stack([np.stack([xx + iso, xy], axis=1), np.stack([xy, yy + iso], axis=1)],
                        axis=1)

    return _Integrals(rate[:, 0], rate[:, 1], tangent(0), tangent(1), tangent(2),
                      moments[:, 0, 6])


@dataclass
class _Integrals:
    """``_slot_integrals`` at N points: ``int z^k gdot dz`` (N, 2) for k = 0, 1, ``int z^k
    dgdot/dtau dz`` (N, 2, 2) for k = 0, 1, 2, and the potential (N,)."""

    rate0: np.ndarray
    rate1: np.ndarray
    tangent0: np.ndarray
    tangent1: np.ndarray
    tangent2: np.ndarray
    potential: np.ndarray

    def put(self, where, other: "_Integrals") -> None:
        """Overwrite the points ``where`` with ``other``'s values."""
        for name, values in vars(other).items():
            getattr(self, name)[where] = values


def _rate_at(law: FlowLaw, tau):
    """gdot (N, 2) 1/s at the stresses ``tau`` (N, 2) Pa."""
    size = np.maximum(np.hypot(tau[:, 0], tau[:, 1]), 1e-300)
    g = (np.maximum(size - law.yield_stress, 0.0) / law.consistency) ** (1.0 / law.flow_index)
    return (g / size)[:, None] * tau


def _inverse(matrix, scale):
    """The inverse of 2x2 matrices (N, 2, 2), each shifted by 1e-14 ``scale`` (N,) times the
    identity (a film that does not yield anywhere has no tangent)."""
    a = matrix + (1e-14 * scale)[:, None, None] * np.eye(2)
    det = a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] * a[:, 1, 0]
    inv = np.empty_like(a)
    inv[:, 0, 0], inv[:, 1, 1] = a[:, 1, 1] / det, a[:, 0, 0] / det
    inv[:, 0, 1], inv[:, 1, 0] = -a[:, 0, 1] / det, -a[:, 1, 0] / det
    return inv


def sliding_slot(law: FlowLaw, gap, gradient, velocity, guess=None) -> SlotFlow:
    """The slot of height ``gap`` (N,) m whose wall z = 0 moves at ``velocity`` (N, 2) m/s
    past the standing wall z = h under the pressure gradient ``gradient`` (N, 2) Pa/m: the
    exact flow of ``law``, pressure and Couette coupled (docs/rheology.md).

    The shear stress is ``tau(z) = tau_0 + G z`` (momentum), the shear rate the law's inverse
    ``gdot(tau)`` (parallel to tau), and ``tau_0`` is the root of the no-slip condition
    ``int_0^h gdot dz = -U``: the minimizer of the convex ``int_0^h psi(tau) dz + U . tau_0``,
    found by Newton's method damped on it (from ``guess``, (N, 2) Pa, or the decoupled
    ``-tau(|U|/h) U/|U| - G h/2``). The flux, with ``u(0) = U``, ``u(h) = 0``, integrated by
    parts, is ``q = -int_0^h z gdot dz``; its derivatives follow by implicit differentiation.
    The integrals over z are Gauss-Legendre on the pieces of the gap between the least stress
    and the yield crossings (``SLOT_NODES`` each). No regularization: the plug has no shear,
    and a sliding wall always shears part of the gap.
    """
    gap = np.asarray(gap, dtype=float)
    G, U = np.asarray(gradient, dtype=float), np.asarray(velocity, dtype=float)
    speed = np.linalg.norm(U, axis=1)
    size = np.linalg.norm(G, axis=1)
    # scales: stress, velocity (the no-slip residual's) and compliance (the tangent's)
    couette = law.shear_stress(speed / gap)
    stress = np.maximum(couette + size * gap + law.yield_stress, 1e-300)
    pressure_rate = np.asarray((np.maximum(size * gap - law.yield_stress, 0.0)
                                / law.consistency) ** (1.0 / law.flow_index))
    velocity_scale = speed + gap * pressure_rate
    compliance = gap * velocity_scale / (gap * stress) + gap / law.consistency \
        * (stress / law.consistency) ** (1.0 / law.flow_index - 1.0)
    if guess is None:
        direction = U / np.maximum(speed, 1e-300)[:, None]
        guess = -couette[:, None] * direction - 0.5 * gap[:, None] * G
    wall = np.array(guess, dtype=float)
    at = _slot_integrals(law, gap, wall, G)  # the integrals at ``wall``, kept up to date
    idx = np.arange(len(gap))  # the points still iterating
    iterations = 0
    for iterations in range(SLOT_MAX_IT + 1):
        residual = at.rate0[idx] + U[idx]
        active = np.linalg.norm(residual, axis=1) > SLOT_TOLERANCE * velocity_scale[idx]
        idx, residual = idx[active], residual[active]
        if not len(idx):
            break
        if iterations == SLOT_MAX_IT:
            raise RuntimeError(f"sliding_slot: the no-slip condition is not met after "
                               f"{SLOT_MAX_IT} Newton iterations at {len(idx)} points")
        step = -np.einsum("ijk,ik->ij", _inverse(at.tangent0[idx], compliance[idx]), residual)
        slope = np.einsum("ij,ij->i", residual, step)  # < 0: a descent direction
        work = np.einsum("ij,ij->i", U[idx], wall[idx])
        energy = at.potential[idx] + work
        noise = 1e-13 * (np.abs(at.potential[idx]) + np.abs(work))  # its round-off
        # Armijo on the convex potential: the full step first (with every integral, the
        # next iteration's), then halving per point where it does not decrease enough
        trial = wall[idx] + step
        full = _slot_integrals(law, gap[idx], trial, G[idx])
        ok = full.potential + np.einsum("ij,ij->i", U[idx], trial) \
            <= energy + 1e-4 * slope + noise
        wall[idx[ok]] = trial[ok]
        at.put(idx[ok], _Integrals(*(v[ok] for v in vars(full).values())))
        todo = np.flatnonzero(~ok)
        rejected = idx[todo]
        alpha = np.full(len(idx), 0.5)
        for _ in range(40):
            if not len(todo):
                break
            j = idx[todo]
            trial = wall[j] + alpha[todo, None] * step[todo]
            value = (_slot_integrals(law, gap[j], trial, G[j], potential_only=True)
                     + np.einsum("ij,ij->i", U[j], trial))
            ok = value <= energy[todo] + 1e-4 * alpha[todo] * slope[todo] + noise[todo]
            wall[j[ok]] = trial[ok]
            todo = todo[~ok]
            alpha[todo] *= 0.5
        wall[idx[todo]] += step[todo]  # no decrease the round-off can see: the full step
        if len(rejected):  # the shortened steps' integrals
            at.put(rejected, _slot_integrals(law, gap[rejected], wall[rejected], G[rejected]))
    I1, M0, M1, M2 = at.rate1, at.tangent0, at.tangent1, at.tangent2
    inv = _inverse(M0, compliance)
    top = _rate_at(law, wall + G * gap[:, None])  # gdot at the standing wall z = h
    stress_gradient = -np.einsum("ijk,ikl->ijl", inv, M1)
    stress_gap = -np.einsum("ijk,ik->ij", inv, top)
    return SlotFlow(
        wall_stress=wall, flux=-I1,
        flux_gradient=-M2 - np.einsum("ijk,ikl->ijl", M1, stress_gradient),
        flux_gap=-gap[:, None] * top - np.einsum("ijk,ik->ij", M1, stress_gap),
        stress_gradient=stress_gradient, stress_gap=stress_gap, iterations=iterations)
