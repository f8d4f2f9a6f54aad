"""Pressure flow factors phi_p(u) of a rough film: Patir-Cheng and modified Bruggeman.

phi_p scales the smooth-film conductance u^3/(12 eta) of the film equation (DESIGN.md s. 2).

- Patir and Cheng, J. Lubr. Technol. 100 (1978) 12, isotropic roughness (gamma = 1):
  phi_p = 1 - 0.90 exp(-0.56 u/sigma), sigma the combined rms height (their fit is for
  u/sigma > 0.5; used as is below).
- Bruggeman effective-medium theory of the local conductivities sigma(u) = u^3, in Kirkpatrick's
  form (Rev. Mod. Phys. 45 (1973) 574), int P(u) (s - u^3) / ((a - 1) s + u^3) du = 0, whose
  non-conducting fraction percolates at 1 - 1/a. The 2D value a = 2 stops the flow at
  A/A0 = 0.5 (Persson, J. Phys.: Condens. Matter 22 (2010) 265004); the seed paper asks for the
  percolation observed in simulations, A/A0 = 0.42 (Dapp, Lücke, Persson and Müser, PRL 108
  (2012) 244301; 0.415 in Wang and Müser, Tribol. Lett. 69 (2021) 38), so a = 1/(1 - 0.42).
  The contact area is the delta at u = 0 of P(u). phi_p = s / ubar^3.
- P(u), the distribution of local separations (Almqvist, Campañá, Prodanov and Persson,
  J. Mech. Phys. Solids 59 (2011) 2355, eq. of P(u) from Persson's theory): the area that loses
  contact between magnifications zeta and zeta + dzeta, -dA(zeta), has the separation
  ubar(zeta) of the surfaces with only the roughness finer than zeta (at the pressure
  p A0/A(zeta) of the apparent contact), spread by that finer roughness' rms height
  h(zeta) as a Gaussian folded at u = 0; the rest, A(q1)/A0, is in contact.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import erf

from .contact import PerssonCurve, Moments, contact_area_ratio, separation
from .roughness import powerlaw_integral

PERCOLATION_AREA = 0.42
"""A/A0 at which the contact percolates and the flow stops (Dapp et al. 2012)."""


class PatirCheng:
    """phi_p = 1 - 0.90 exp(-0.56 u/sigma) (Patir and Cheng 1978, isotropic roughness)."""

    def __init__(self, rms_height: float):
        self.sigma = rms_height

    def value(self, u):
        """phi_p at separations ``u`` (m)."""
        return 1.0 - 0.90 * np.exp(-0.56 * u / self.sigma)

    def derivative(self, u):
        """d phi_p / du, 1/m."""
        return 0.90 * 0.56 / self.sigma * np.exp(-0.56 * u / self.sigma)


def bruggeman(weights: np.ndarray, u_nodes: np.ndarray, area: np.ndarray,
              percolation: float = PERCOLATION_AREA) -> np.ndarray:
    """Effective conductance s (m^3) of each row of a discretised P(u).

    Solves area/(a - 1) + sum_j W_j (s - u_j^3)/((a - 1) s + u_j^3) = 0 by bisection in ln s,
    a = 1/(1 - percolation); s = 0 where area >= percolation.

    Args:
        weights: (n, m) probabilities of the nodes ``u_nodes`` (m), rows summing to 1 - area.
        area: (n,) contact fraction A/A0 (the delta at u = 0).
    """
    am1 = 1.0 / (1.0 - percolation) - 1.0
    c = u_nodes[None, :] ** 3

    def residual(s):
        return area / am1 + np.sum(weights * (s[:, None] - c) / (am1 * s[:, None] + c), axis=1)

    lo = np.full(area.shape, math.log(c.min() * 1e-6))
    hi = np.full(area.shape, math.log(c.max() * 10))
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        neg = residual(np.exp(mid)) < 0
        lo, hi = np.where(neg, mid, lo), np.where(neg, hi, mid)
    return np.where(area >= percolation, 0.0, np.exp(0.5 * (lo + hi)))


class SeparationDistribution:
    """P(u) of Persson's theory (Almqvist et al. 2011) for a ``PerssonCurve``.

    Args:
        curve: u(p) and A/A0(p) of the full spectrum.
        levels: number of magnifications zeta (log-spaced spectrum nodes).
        bins: number of log-spaced separation bins.
    """

    def __init__(self, curve: PerssonCurve, levels: int = 40, bins: int = 240):
        sp, e_star = curve.spectrum, curve.effective_modulus
        self.curve = curve
        self.idx = np.unique(np.round(np.linspace(0, sp.q.size - 2, levels)).astype(int))
        self.q = sp.q[self.idx]
        h2_above = powerlaw_integral(sp.q, sp.q * sp.C)
        self.h = np.sqrt(2 * math.pi * (h2_above[-1] - h2_above[self.idx]))  # finer than zeta
        # apparent-contact area A(zeta) needs the moment up to zeta
        self.m2 = powerlaw_integral(sp.q, sp.q**3 * sp.C)[self.idx]
        # separations of the finer roughness, on the curve's pressure grid (levels x pressures)
        self.p = curve.p
        self.u_fine = np.array([separation(Moments.of(sp, i), e_star, self.p, curve.gamma)
                                for i in self.idx])
        h_rms = sp.rms_height
        self.edges = np.concatenate([[0.0], np.geomspace(1e-5 * h_rms,
                                                         curve.u.max() + 8 * h_rms, bins)])
        self.u_nodes = 0.5 * (self.edges[1:] + self.edges[:-1])

    def weights(self, p0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(weights (n, bins), contact area (n,)) of P(u) at mean pressures ``p0`` (Pa)."""
        e_star = self.curve.effective_modulus
        with np.errstate(divide="ignore"):
            a_zeta = np.where(self.m2[None, :] > 0,
                              erf(p0[:, None] / (e_star * np.sqrt(math.pi * self.m2[None, :]))),
                              1.0)
        a_end = contact_area_ratio(self.curve.spectrum, e_star, p0)
        a_all = np.concatenate([a_zeta, a_end[:, None]], axis=1)  # (n, levels + 1)
        loss = a_all[:, :-1] - a_all[:, 1:]  # area losing contact in each interval
        lp = np.log(self.p)
        p1 = p0[:, None] / np.maximum(a_zeta, 1e-300)
        u1 = np.empty_like(p1)
        for k in range(self.idx.size):  # separation of the finer roughness at p0 A0/A(zeta)
            u1[:, k] = np.interp(np.log(p1[:, k]), lp, self.u_fine[k])
        h = np.maximum(self.h, 1e-3 * self.edges[1])  # at the interval's lower magnification
        e = self.edges[None, None, :]
        s2 = math.sqrt(2.0) * h[None, :, None]
        cdf = 0.5 * (erf((e - u1[..., None]) / s2) + erf((e + u1[..., None]) / s2))
        cdf[..., -1] = 1.0  # what lies above the last edge is put in the last bin
        w = np.einsum("nk,nkj->nj", loss, np.diff(cdf, axis=2))
        return w, a_end

    def flow_factor(self, p0: np.ndarray, ubar: np.ndarray) -> np.ndarray:
        """Bruggeman phi_p at mean pressures ``p0`` (Pa) with mean separations ``ubar`` (m)."""
        w, area = self.weights(p0)
        return bruggeman(w, self.u_nodes, area) / ubar**3
