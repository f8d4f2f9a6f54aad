"""The closures of the film equation for one scene: p_cont(u), A/A0(u) and phi_p(u).

``closures_for_scene(scene)`` builds the closures a resolved scene names (docs/design.md s. 2):
``[effects]`` contact and flow_factor must be decided already, by
``treadsim.problem.resolve``; ``auto`` is refused here. ``richest_choices`` says what a surface
model can serve at most (the choice ``auto`` starts from). The returned ``Closures`` take the
mean separation ``u`` (m, numpy arrays) and return SI values. The physics lives elsewhere:
``roughness`` (spectra), ``contact`` (Persson theory), ``flowfactor`` (Patir-Cheng,
Bruggeman) and ``tables`` (the cached, interpolated form used at Newton speed).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError

SPECTRAL_MODELS = ("self-affine", "spectrum", "profiles")


class Closures:
    """Closures as functions of the mean separation ``u`` (m), vectorised over numpy arrays.

    Attributes:
        contact_choice: ``none`` | ``exponential`` | ``persson``.
        flow_factor_choice: ``none`` | ``patir-cheng`` | ``bruggeman``.
        has_area: whether ``contact_area_ratio`` is defined (Persson theory only).
    """

    def __init__(self, contact_choice: str, flow_factor_choice: str, *, contact, flow,
                 info: dict, interface=None):
        self.contact_choice = contact_choice
        self.flow_factor_choice = flow_factor_choice
        self._contact, self._flow, self._info = contact, flow, info
        self.interface = interface
        """The disjoining law (``physics.interface``), None: none. ``closures_for_scene``
        builds the closures without it; ``treadsim.problem.resolve`` adds it when the
        interface effect is on (``with_interface``)."""
        self.has_area = hasattr(contact, "area")

    def with_interface(self, interface) -> "Closures":
        """The same closures with the disjoining law ``interface`` (None: without one)."""
        return Closures(self.contact_choice, self.flow_factor_choice, contact=self._contact,
                        flow=self._flow, info=self._info, interface=interface)

    def with_contact(self, contact_choice: str, contact, info: dict) -> "Closures":
        """The same closures with another contact law (a compliant layer's wall) and ``info``
        added."""
        return Closures(contact_choice, self.flow_factor_choice, contact=contact,
                        flow=self._flow, info=self._info | info, interface=self.interface)

    def contact_pressure(self, u):
        """Asperity contact pressure p_cont(u), Pa."""
        return self._contact.pressure(np.asarray(u, dtype=float))

    def contact_pressure_derivative(self, u):
        """d p_cont / du, Pa/m (<= 0)."""
        return self._contact.pressure_derivative(np.asarray(u, dtype=float))

    def normal_stress(self, u):
        """The film's normal stress beside the fluid pressure: p_cont(u) + Pi(u), Pa (what a
        structure's balance takes; ``physics.film.normal_stress`` in UFL)."""
        pressure = self.contact_pressure(u)
        if self.interface is None:
            return pressure
        return pressure + self.interface.pressure(np.asarray(u, dtype=float))

    def normal_stress_derivative(self, u):
        """d(p_cont + Pi)/du, Pa/m."""
        slope = self.contact_pressure_derivative(u)
        if self.interface is None:
            return slope
        return slope + self.interface.pressure_derivative(np.asarray(u, dtype=float))

    def has_normal_stress(self) -> bool:
        """Whether anything but the fluid carries load (a contact law or a disjoining film)."""
        return self.contact_choice != "none" or self.interface is not None

    def contact_area_ratio(self, u):
        """Relative contact area A/A0(u), or None when the contact model has no area."""
        return self._contact.area(np.asarray(u, dtype=float)) if self.has_area else None

    def flow_factor(self, u):
        """Pressure flow factor phi_p(u), dimensionless (1 for a smooth film)."""
        return self._flow.value(np.asarray(u, dtype=float))

    def flow_factor_derivative(self, u):
        """d phi_p / du, 1/m."""
        return self._flow.derivative(np.asarray(u, dtype=float))

    def describe(self) -> dict:
        """Choices and the numbers behind them, for summary.json (SI)."""
        return {"contact": self.contact_choice, "flow_factor": self.flow_factor_choice,
                "has_area": self.has_area, **self._info,
                **({"interface": self.interface.describe()} if self.interface else {})}


class NoContact:
    """p_cont = 0: the surfaces never touch (smooth)."""

    def pressure(self, u):
        return np.zeros_like(u)

    def pressure_derivative(self, u):
        return np.zeros_like(u)


class ExponentialContact:
    """Eq. (8) of the seed paper: p_cont = beta E* exp(-u/u0), Pa (no contact area)."""

    def __init__(self, beta: float, u0: float, effective_modulus: float):
        self.beta, self.u0, self.effective_modulus = beta, u0, effective_modulus

    def pressure(self, u):
        return self.beta * self.effective_modulus * np.exp(-u / self.u0)

    def pressure_derivative(self, u):
        return -self.pressure(u) / self.u0


class UnitFlowFactor:
    """phi_p = 1: plain Reynolds flow in a film of thickness u."""

    def value(self, u):
        return np.ones_like(u)

    def derivative(self, u):
        return np.zeros_like(u)


def check_choice(field: str, choice: str, model: str) -> None:
    """SceneError when the surface ``model`` cannot serve the closure ``choice`` of ``field``
    (``effects.contact`` or ``effects.flow_factor``)."""
    allowed = _ALLOWED[field]
    if choice not in allowed[model]:
        raise SceneError(field, choice, f"needs {_NEEDS[choice]}; surface.model = {model!r} "
                         f"allows " + ", ".join(allowed[model]))


_NEEDS = {
    "exponential": "a rough surface (exponential, self-affine, spectrum or profiles)",
    "persson": "a roughness spectrum (self-affine, spectrum or profiles)",
    "patir-cheng": "an rms roughness (self-affine, spectrum or profiles)",
    "bruggeman": "a roughness spectrum (self-affine, spectrum or profiles)",
    "none": "",
}
_CONTACT_ALLOWED = {"smooth": ("none",), "exponential": ("none", "exponential")} | {
    m: ("none", "exponential", "persson") for m in SPECTRAL_MODELS}
_FLOW_ALLOWED = {"smooth": ("none",), "exponential": ("none",)} | {
    m: ("none", "patir-cheng", "bruggeman") for m in SPECTRAL_MODELS}


_ALLOWED = {"effects.contact": _CONTACT_ALLOWED, "effects.flow_factor": _FLOW_ALLOWED}


def richest_choices(model: str) -> tuple[str, str]:
    """(contact, flow factor): the most complete closures the surface ``model`` serves
    (smooth: none, none; exponential: exponential, none; spectral: persson, bruggeman)."""
    if model in SPECTRAL_MODELS:
        return "persson", "bruggeman"
    return ("exponential" if model == "exponential" else "none"), "none"


def closures_for_scene(scene) -> Closures:
    """The closures a resolved scene names (see the module docstring).

    Raises:
        ValueError: ``effects.contact`` or ``effects.flow_factor`` is still ``auto``.
        SceneError: a choice that the surface model cannot serve, or an invalid spectrum /
            profile file.
    """
    contact_choice, flow_choice = scene.effects.contact, scene.effects.flow_factor
    if "auto" in (contact_choice, flow_choice):
        raise ValueError("closures_for_scene needs decided closures: resolve the scene first "
                         "(treadsim.problem.resolve)")
    check_choice("effects.contact", contact_choice, scene.surface.model)
    check_choice("effects.flow_factor", flow_choice, scene.surface.model)
    e_star = scene.rubber.effective_modulus
    info: dict = {"effective_modulus_pa": e_star}
    if scene.surface.model not in SPECTRAL_MODELS:
        if contact_choice == "exponential":
            contact = ExponentialContact(scene.surface.beta, scene.surface.u0, e_star)
            info |= {"beta": scene.surface.beta, "u0_m": scene.surface.u0}
        else:
            contact = NoContact()
        closures = Closures(contact_choice, flow_choice, contact=contact, flow=UnitFlowFactor(),
                            info=info)
        check_load_range(scene, closures)
        return closures

    from .flowfactor import PatirCheng
    from .roughness import spectrum_for_surface
    from .tables import closure_table

    spectrum = spectrum_for_surface(scene.surface)
    info |= {"rms_height_m": spectrum.rms_height, "rms_slope": spectrum.rms_slope}
    table = None
    if contact_choice in ("persson", "exponential") or flow_choice == "bruggeman":
        table = closure_table(spectrum, e_star, scene.numerics.closure_points)
        info |= table.describe()
    if table is not None:  # eq. (8) with beta, u0 from the theory's small-pressure limit
        info |= {"beta": table.beta, "u0_m": table.u0_m}
    if contact_choice == "persson":
        contact = table.contact()
    elif contact_choice == "exponential":
        contact = ExponentialContact(table.beta, table.u0_m, e_star)
    else:
        contact = NoContact()
    if flow_choice == "bruggeman":
        flow = table.flow_factor()
    elif flow_choice == "patir-cheng":
        flow = PatirCheng(spectrum.rms_height)
    else:
        flow = UnitFlowFactor()
    closures = Closures(contact_choice, flow_choice, contact=contact, flow=flow, info=info)
    check_load_range(scene, closures, spectrum, table)
    return closures


def check_load_range(scene, closures: Closures, spectrum=None, table=None) -> None:
    """SceneError when the load or the initial film lies outside what the closures describe.

    - ``load.nominal_pressure`` must be below the largest contact pressure of the law: for
      Persson's the pressure at A/A0 = ``contact.FULL_CONTACT`` (full contact); for the
      exponential law beta E* (its equilibrium separation u0 ln(beta E* / p0) is then > 0).
    - ``load.initial_separation`` below the equilibrium separation is an opening film, which
      takes fluid in: the film must conduct there (phi_p > 0).
    """
    from .contact import FULL_CONTACT, pressure_at_area

    p0, u0 = scene.load.nominal_pressure, scene.load.initial_separation
    rubber = f"rubber.youngs_modulus = {scene.rubber.youngs_modulus:g} Pa"
    if closures.contact_choice == "persson":
        p_max = pressure_at_area(spectrum, scene.rubber.effective_modulus, FULL_CONTACT)
        if p0 >= p_max:
            raise SceneError("load.nominal_pressure", p0, f"must be < {p_max:.3g} Pa with "
                             f"{rubber} and this surface: above it A/A0 > {FULL_CONTACT:g} "
                             "(full contact), beyond Persson's contact law")
    elif closures.contact_choice == "exponential":
        p_max = float(closures.contact_pressure([0.0])[0])  # beta E*
        if p0 >= p_max:
            raise SceneError("load.nominal_pressure", p0, f"must be < beta E* = {p_max:.3g} Pa "
                             f"with {rubber}: the exponential contact law's largest pressure")
    else:
        return
    try:
        u_eq = equilibrium_separation(closures.contact_pressure, p0)
    except ValueError:  # p_cont(u) = p0 has no root at a physical separation
        raise SceneError("load.nominal_pressure", p0, f"is beyond the contact law with {rubber}: "
                         "no separation where the asperities carry it") from None
    if u0 < u_eq and float(closures.flow_factor([u0])[0]) <= 0.0:
        conducts = float(np.exp(table.lnu[np.argmax(table.phi > 0)]))
        raise SceneError("load.initial_separation", u0, f"below the equilibrium separation "
                         f"({u_eq:.3g} m) the film must take fluid in, but it does not conduct "
                         f"below {conducts:.3g} m (phi_p = 0): must be >= {conducts:.3g} m")


EQUILIBRIUM_RANGE = (1e-12, 1.0)
"""Separations (m) searched for the equilibrium."""


def equilibrium_separation(normal_stress, p0: float) -> float | None:
    """The separation where the film's normal stress carries the whole load,
    ``p_cont(u) + Pi(u) = p0`` (m): the largest root, the one a squeeze approaches from above
    (below an attractive disjoining film's, a second root is unstable); None where the stress
    never reaches p0 (no contact law; an attractive film with no contact).

    Args:
        normal_stress: p_cont(u) + Pi(u) (Pa) of an array of separations (m)
            (``Closures.normal_stress``; ``Closures.contact_pressure`` for the asperities'
            own).
        p0: the nominal pressure, Pa.
    """
    from scipy.optimize import brentq

    lo, hi = EQUILIBRIUM_RANGE
    f = lambda lu: float(normal_stress(np.array([math.exp(lu)]))[0]) / p0 - 1.0  # noqa: E731
    if f(math.log(hi)) > 0:
        return hi
    grid = np.linspace(math.log(hi), math.log(lo), 481)  # 20 per decade, downwards
    values = normal_stress(np.exp(grid)) / p0 - 1.0
    above = np.flatnonzero(values > 0)
    if len(above) == 0:
        return None
    k = above[0]  # values[k - 1] <= 0 < values[k]
    return math.exp(brentq(f, grid[k], grid[k - 1], xtol=1e-14, rtol=1e-13))
