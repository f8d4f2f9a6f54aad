"""The flow laws of treadsim/physics/rheology.py against a second method written here: the slot
flux from the velocity profile, integrated numerically from the constitutive law alone.

In a slot of height h under a pressure gradient G the shear stress is ``tau(y) = G y`` (y from
the mid-plane); the shear rate follows from inverting ``tau = tau_y + K gdot^n`` (0 where
``|tau| <= tau_y``: the plug), the velocity from integrating the shear rate from the wall
(no slip), and the flux from integrating the velocity across the gap. None of the closed forms
is used for the reference. Last, the plane Couette drag of a held block in each law, through
a whole run.
"""

import math
from fractions import Fraction

import numpy as np
import pytest
from scipy.integrate import quad

from treadsim.fem import MPI
from treadsim.physics.rheology import FlowLaw, HerschelBulkley, Newtonian, PowerLaw
from treadsim.run import run_scene
from treadsim.scene import scene_from_dict

H = 10e-6
"""Gap, m."""


def shear_rate(law: FlowLaw, stress: float) -> float:
    """gdot (1/s) at the shear stress ``stress`` >= 0 (Pa), from the constitutive law."""
    excess = stress - law.yield_stress
    return 0.0 if excess <= 0 else (excess / law.consistency) ** (1.0 / law.flow_index)


def profile_flux(law: FlowLaw, gradient: float, gap: float = H) -> float:
    """Flux per unit width (m^2/s) of the slot from the integrated velocity profile."""
    half = gap / 2
    plug = min(law.yield_stress / gradient, half)

    def velocity(y):  # no slip at y = h/2; the plug (|y| < plug) moves with its edge's speed
        y = max(y, plug)
        return quad(lambda s: shear_rate(law, gradient * s), y, half, epsabs=0,
                    epsrel=1e-13, limit=200)[0]

    return 2 * quad(velocity, 0.0, half, points=[plug] if 0 < plug < half else None,
                    epsabs=0, epsrel=1e-12, limit=200)[0]


LAWS = {
    "newtonian": Newtonian(1.4),
    "power-law n=0.4": PowerLaw(10.0, 0.4),
    "power-law n=1.6": PowerLaw(0.5, 1.6),
    "bingham": HerschelBulkley(2.0, 1.0, 50.0),
    "herschel-bulkley n=0.5": HerschelBulkley(8.0, 0.5, 30.0),
}


@pytest.mark.parametrize("name", LAWS)
@pytest.mark.parametrize("wall_over_yield", [1.001, 1.05, 2.0, 20.0])
def test_slot_flux_is_the_integrated_velocity_profile(name, wall_over_yield):
    law = LAWS[name]
    # the gradient whose wall stress G h / 2 is wall_over_yield x tau_y (x 100 Pa without one)
    wall = wall_over_yield * (law.yield_stress or 100.0)
    gradient = 2 * wall / H
    exact = law.slot_flux(H, gradient)
    assert exact > 0
    assert exact == pytest.approx(profile_flux(law, gradient), rel=1e-9)


def test_no_flow_below_yield_and_the_leak_of_the_regularized_film():
    law = HerschelBulkley(2.0, 1.0, 50.0, regularization=1e-6)
    below = 0.9 * law.yield_gradient(H)
    assert law.slot_flux(H, below) == 0.0
    assert profile_flux(law, below) == 0.0
    k = law.regularized_conductance(H, below**2, 0.0)
    assert k == pytest.approx(1e-6 * H**3 / (12 * 2.0), rel=1e-12)  # Bingham: delta h^3/(12 mu_p)


def test_bingham_is_buckingham_reiner_and_the_factored_form_keeps_its_digits():
    """q = G h^3 (1 - a)^2 (2 + a) / (24 mu_p); near yield the expanded
    G h^3 (2 - 3a + a^3) / (24 mu_p) loses the digits the factored form keeps."""
    mu, tau_y = 2.0, 50.0
    law = HerschelBulkley(mu, 1.0, tau_y)
    for a in (0.5, 0.9, 1 - 1e-4):
        gradient = 2 * tau_y / (a * H)
        a_exact = 2 * tau_y / (gradient * H)
        buckingham = gradient * H**3 * (1 - a_exact) ** 2 * (2 + a_exact) / (24 * mu)
        assert law.slot_flux(H, gradient) == pytest.approx(buckingham, rel=1e-10)
    gradient = 2 * tau_y / ((1 - 1e-7) * H)  # a = 1 - 1e-7
    a = Fraction(2 * tau_y) / (Fraction(gradient) * Fraction(H))  # exact rational arithmetic
    reference = float(Fraction(gradient) * Fraction(H) ** 3 * (1 - a) ** 2 * (2 + a) / (24 * mu))
    a_float = 2 * tau_y / (gradient * H)
    expanded = gradient * H**3 * (2 - 3 * a_float + a_float**3) / (24 * mu)
    assert law.slot_flux(H, gradient) == pytest.approx(reference, rel=1e-8)
    assert abs(expanded / reference - 1) > 1e-3


@pytest.mark.parametrize("n", [0.4, 1.0, 1.6])
def test_power_law_flux_is_the_closed_form(n):
    """q = (2n/(2n+1)) (h/2)^(2+1/n) (G/K)^(1/n), the cubic law at n = 1."""
    K, G = 3.0, 4e7
    law = PowerLaw(K, n)
    closed = (2 * n / (2 * n + 1)) * (H / 2) ** (2 + 1 / n) * (G / K) ** (1 / n)
    assert law.slot_flux(H, G) == pytest.approx(closed, rel=1e-13)
    if n == 1.0:
        assert law.slot_flux(H, G) == pytest.approx(G * H**3 / (12 * K), rel=1e-13)


def test_the_gradient_floor_only_acts_below_it():
    law = PowerLaw(10.0, 0.4, regularization=1e-4)
    G, floor = 1e7, 1e3
    exact = law.slot_flux(H, G) / G
    assert law.regularized_conductance(H, G**2, floor) == pytest.approx(exact, rel=1e-7)
    assert np.isfinite(law.regularized_conductance(H, 0.0, floor))
    assert law.regularized_conductance(H, 0.0, floor) > 0


@pytest.mark.parametrize("name", LAWS)
def test_couette_stress_is_the_linear_profile_of_the_law(name):
    """Plane Couette flow (no pressure gradient): the stress is uniform, so the velocity
    profile is linear and the stress is the law's at U/h; the profile integrated back gives U."""
    law, U = LAWS[name], 1e-3
    tau = law.shear_stress(U / H)
    expected = law.yield_stress + law.consistency * (U / H) ** law.flow_index
    assert tau == pytest.approx(expected, rel=1e-14)
    assert quad(lambda y: shear_rate(law, tau), 0, H)[0] == pytest.approx(U, rel=1e-12)
    assert law.shear_stress(0.0) == 0.0
    assert math.isclose(law.apparent_viscosity(U / H) * U / H, tau, rel_tol=1e-14)


GAP, SPEED, SIDE = 10e-6, 1e-3, 5e-3


@pytest.mark.parametrize("fluid, stress", [
    ({"viscosity": 1.4}, 1.4 * SPEED / GAP),
    ({"model": "power-law", "consistency": 10.0, "flow_index": 0.4}, 10.0 * (SPEED / GAP) ** 0.4),
    ({"model": "power-law", "consistency": 0.05, "flow_index": 1.6}, 0.05 * (SPEED / GAP) ** 1.6),
    ({"model": "herschel-bulkley", "consistency": 1.4, "flow_index": 1.0, "yield_stress": 80.0},
     80.0 + 1.4 * SPEED / GAP),
])
def test_plane_couette_drag_of_each_law(fluid, stress):
    """A smooth flat rigid block held at gap h over a substrate sliding at U: no pressure, the
    linear velocity profile, the law's stress at U/h over the area: F_x = eta U A / h
    (Newtonian), K (U/h)^n A (power law), (tau_y + mu_p U/h) A (Bingham); without a
    pressure gradient the coupled slot law is plane Couette flow."""
    sc = scene_from_dict({
        "geometry": {"kind": "rectangle", "length": SIDE, "width": SIDE},
        "surface": {"model": "smooth"}, "fluid": fluid,
        "load": {"mode": "gap", "initial_separation": GAP},
        "sliding": {"velocity": SPEED, "start": 1.0},
        "effects": {"block": "rigid"}, "numerics": {"mesh_size": 2.0},
        "time": {"start": 1.5, "end": 2.0}})
    result = run_scene(sc, None, MPI.COMM_WORLD, [], progress=False)
    # a Newtonian film keeps the cheap method; another law takes the coupled slot law
    newtonian = "model" not in fluid
    assert result.summary["effects"]["sliding"]["choice"] == ("uniform" if newtonian
                                                              else "couette")
    assert result.summary["effects"]["method"]["choice"] == "full"
    drag = result.series["friction_force_n"][-1]
    assert drag == pytest.approx(stress * SIDE**2, rel=1e-9)
