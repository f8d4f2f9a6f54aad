"""Disjoining pressure: the normal stress a molecularly thin film carries beside the fluid's
hydrodynamic pressure and the asperities' contact pressure (the seed paper's section 3: a
wetting fluid leaves a film that the load cannot squeeze out; a non-wetting one dewets).

Two laws of the film gap ``h`` (m), each giving ``Pi(h)`` (Pa, positive: repulsive) on floats,
numpy arrays and UFL expressions alike:

- ``VanDerWaals``: ``Pi = A_H / (6 pi h^3)`` (Israelachvili, Intermolecular and Surface Forces,
  3rd ed., eq. 13.11, with the sign of the disjoining pressure), ``A_H`` the Hamaker constant
  of substrate-fluid-rubber, J: ``A_H > 0`` a wetting film that stops at
  ``h_eq = (A_H / (6 pi p0))^(1/3)`` under ``p0``; ``A_H < 0`` an unstable film that drains
  faster to the contact;
- ``Exponential``: a hydration (structural) force ``Pi = P_s exp(-h / lambda)``, with its
  equilibrium ``h_eq = lambda ln(P_s / p0)`` for ``P_s > p0``.

It acts where the asperity contact acts, as a function of the same separation (the block's
``u``, or the local one of a free tilt or a compliant layer): ``physics.closures.Closures``
adds it to ``p_cont`` as the film's ``normal_stress``, and every structure's balance row takes
``normal_stress`` (``physics.film.normal_stress`` in UFL). It is no contact: the contact area,
the contact share of the load and the asperities' friction stay the asperities'.
"""

from __future__ import annotations

import math

import numpy as np


def _exp(x):
    """exp of a float, numpy array or UFL expression."""
    if isinstance(x, (int, float, np.ndarray, np.floating)):
        return np.exp(x)
    import ufl

    return ufl.exp(x)


class VanDerWaals:
    """``Pi(h) = A_H / (6 pi h^3)``, Pa, with the Hamaker constant ``A_H`` (J, signed)."""

    model = "van-der-waals"
    strength_field = "hamaker_constant"
    """The ``[interface]`` field that sets the film's strength (named in its errors)."""

    def __init__(self, hamaker_constant: float):
        self.hamaker_constant = float(hamaker_constant)

    def pressure(self, h):
        return self.hamaker_constant / (6.0 * math.pi * h ** 3)

    def pressure_derivative(self, h):
        """dPi/dh, Pa/m."""
        return -self.hamaker_constant / (2.0 * math.pi * h ** 4)

    def equilibrium(self, p0: float) -> float | None:
        """The gap where the film alone carries ``p0`` (Pa), m; None when it attracts."""
        if self.hamaker_constant <= 0:
            return None
        return (self.hamaker_constant / (6.0 * math.pi * p0)) ** (1.0 / 3.0)

    def describe(self) -> dict:
        return {"model": self.model, "hamaker_constant_j": self.hamaker_constant}

    def words(self) -> str:
        """The law in words, with its parameter (the interface effect's reason)."""
        return (f"Pi = A_H / (6 pi h^3) (A_H = {self.hamaker_constant:.3g} J"
                + (", attractive: the film dewets" if self.hamaker_constant < 0 else "") + ")")


class Exponential:
    """``Pi(h) = P_s exp(-h / lambda)``, Pa: ``pressure_scale`` P_s (Pa), ``decay_length``
    lambda (m)."""

    model = "exponential"
    strength_field = "pressure_scale"

    def __init__(self, pressure_scale: float, decay_length: float):
        self.pressure_scale, self.decay_length = float(pressure_scale), float(decay_length)

    def pressure(self, h):
        return self.pressure_scale * _exp(-h / self.decay_length)

    def pressure_derivative(self, h):
        """dPi/dh, Pa/m."""
        return -self.pressure(h) / self.decay_length

    def equilibrium(self, p0: float) -> float | None:
        """The gap where the film alone carries ``p0`` (Pa), m; None when ``P_s <= p0``."""
        if self.pressure_scale <= p0:
            return None
        return self.decay_length * math.log(self.pressure_scale / p0)

    def describe(self) -> dict:
        return {"model": self.model, "pressure_scale_pa": self.pressure_scale,
                "decay_length_m": self.decay_length}

    def words(self) -> str:
        return (f"Pi = P_s exp(-h / lambda) (P_s = {self.pressure_scale:.3g} Pa, lambda = "
                f"{self.decay_length:.3g} m)")


INTERFACE_LAWS = {"van-der-waals": lambda i: VanDerWaals(i.hamaker_constant),
                  "exponential": lambda i: Exponential(i.pressure_scale, i.decay_length)}
"""``interface.model`` -> the law built from the scene's ``[interface]`` table (the registry
of disjoining laws; ``none`` has no entry)."""


def interface_law(interface):
    """The disjoining law of a scene's ``[interface]`` table, None for ``model = "none"``."""
    build = INTERFACE_LAWS.get(interface.model)
    return None if build is None else build(interface)
