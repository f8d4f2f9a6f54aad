"""A disjoining film (``[interface]``, treadsim/physics/interface.py) against closed forms and a
1D reference: the squeeze of a strip whose x sides drain and y sides are closed is exactly the
ODE ``du/dt = -(p0 - p_cont(u) - Pi(u)) u^3 / (12 eta <psi>)``, ``<psi> = w^2 / 12``
(docs/model.md), solved here by scipy to 1e-10.

- van der Waals, wetting (A_H > 0): the film stops at ``h_eq = (A_H / (6 pi p0))^(1/3)`` and
  never passes it; without the interface it thins past;
- a hydration film: ``h_eq = lambda ln(P_s / p0)``; on a rough surface the end state balances
  ``p0 = p_cont(u) + Pi(u)``;
- dewetting (A_H < 0): the film reaches the contact sooner, at the reference's time;
- every structure's Jacobian with the interface's part against PETSc's finite differences.
"""

import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import run_cli

from treadsim.fem import MPI  # noqa: F401 - import order (treadsim.fem)
from treadsim.errors import SceneError
from treadsim.problem import resolve
from treadsim.run import run
from treadsim.scene import scene_from_dict

W, ETA, P0, E, NU = 2e-3, 1e-3, 1e5, 5e6, 0.5
A_WET = 1e-19
"""A Hamaker constant of a wetting film, J (h_eq = 3.76 nm under P0)."""
BETA, U0 = 0.5, 50e-9
"""The exponential contact law's beta and u0 (eq. 8): p_cont = beta E* exp(-u / u0)."""
E_STAR = E / (1 - NU ** 2)


def strip(interface=None, surface=None, end=1e4, **numerics) -> dict:
    """The 2 x 40 mm strip drained at x- and x+ (rigid, Newtonian, 1 um at t0, until ``end``
    s)."""
    raw = {"geometry": {"kind": "rectangle", "length": W, "width": 40e-3,
                        "drained_sides": ["x-", "x+"]},
           "rubber": {"youngs_modulus": E, "poisson_ratio": NU, "thickness": 6e-3},
           "surface": surface or {"model": "smooth"},
           "fluid": {"viscosity": ETA},
           "load": {"nominal_pressure": P0, "initial_separation": 1e-6},
           "time": {"end": end},
           "effects": {"block": "rigid"},
           "numerics": numerics}
    if interface is not None:
        raw["interface"] = interface
    return raw


def rough(u0=U0):
    return {"model": "exponential", "beta": BETA, "u0": u0}


def contact(u, u0=U0):
    return BETA * E_STAR * np.exp(-u / u0)


def reference_time(stress, u_target: float) -> float:
    """The 1D strip's time (s) from 1 um to ``u_target`` (m), ``stress(u)`` the normal stress
    beside the fluid (Pa)."""
    mean_psi = W ** 2 / 12

    def rate(_, y):  # y = ln u
        u = math.exp(y[0])
        return [-(P0 - stress(u)) * u ** 2 / (12 * ETA * mean_psi)]

    hit = lambda t, y: y[0] - math.log(u_target)  # noqa: E731
    hit.terminal = True
    sol = solve_ivp(rate, (0, 1e6), [math.log(1e-6)], method="LSODA", rtol=1e-10,
                    atol=1e-12, events=hit)
    return float(sol.t_events[0][0])


def arrival(series, u_target: float) -> float:
    """The first time the run's separation reaches ``u_target``, linear in log between rows."""
    t, u = series["time_s"], series["separation_m"]
    i = int(np.argmax(u <= u_target))
    assert i > 0 and u[i] <= u_target
    s = math.log(u[i - 1] / u_target) / math.log(u[i - 1] / u[i])
    return float(math.exp((1 - s) * math.log(t[i - 1]) + s * math.log(t[i])))


@pytest.mark.parametrize("method", ["reduced", pytest.param("full", marks=pytest.mark.slow)])
def test_a_wetting_film_stops_at_the_van_der_waals_equilibrium(method):
    h_eq = (A_WET / (6 * math.pi * P0)) ** (1 / 3)
    scene = scene_from_dict(strip({"model": "van-der-waals", "hamaker_constant": A_WET},
                                  method=method))
    result = run(scene)
    u = result.series["separation_m"]
    assert u[-1] == pytest.approx(h_eq, rel=1e-2)
    assert u.min() >= h_eq * (1 - 1e-4)  # never below it
    assert result.summary["equilibrium"]["separation_m"] == pytest.approx(h_eq, rel=1e-9)
    stress = lambda h: A_WET / (6 * math.pi * h ** 3)  # noqa: E731
    for target in (3 * h_eq, 1.2 * h_eq):
        assert arrival(result.series, target) == pytest.approx(
            reference_time(stress, target), rel=1e-2)


def test_without_the_interface_the_strip_thins_past_the_equilibrium():
    h_eq = (A_WET / (6 * math.pi * P0)) ** (1 / 3)
    result = run(scene_from_dict(strip()))
    assert result.series["separation_m"][-1] < 0.5 * h_eq
    assert result.summary["effects"]["interface"]["choice"] == "none"


def test_a_hydration_film_stops_at_its_exponential_equilibrium():
    """(Its approach is slow: the linearized decay time ``12 eta <psi> lambda / (p0 h^3)`` is
    about 3000 s.)"""
    scale, decay = 1e6, 1e-9
    result = run(scene_from_dict(strip({"model": "exponential", "pressure_scale": scale,
                                        "decay_length": decay}, end=1e6)))
    assert result.series["separation_m"][-1] == pytest.approx(decay * math.log(scale / P0),
                                                              rel=1e-2)


def test_on_a_rough_surface_the_end_state_balances_the_load_with_contact_and_film():
    """A hydration film of the roughness's own scale: the run ends where
    ``p_cont(u) + Pi(u) = p0``, thicker than the asperities alone would leave it."""
    scale, decay = 1e6, 50e-9
    film = lambda h: scale * np.exp(-h / decay)  # noqa: E731
    result = run(scene_from_dict(strip({"model": "exponential", "pressure_scale": scale,
                                        "decay_length": decay}, rough())))
    u = result.series["separation_m"][-1]
    assert (contact(u) + film(u)) / P0 == pytest.approx(1.0, abs=1e-3)
    alone = U0 * math.log(BETA * E_STAR / P0)
    assert u > alone * 1.01
    assert result.series["contact_pressure_pa"][-1] == pytest.approx(contact(u), rel=1e-6)


def test_a_dewetting_film_reaches_the_contact_sooner_at_the_reference_time():
    """Asperities of u0 = 2 nm stop the film near 7 nm, where A_H = -1e-19 J pulls with
    0.16 p0."""
    attractive, u0 = -1e-19, 2e-9
    target = 1.05 * u0 * math.log(BETA * E_STAR / P0)  # just above the asperities' balance
    wet = run(scene_from_dict(strip(surface=rough(u0))))
    dry = run(scene_from_dict(strip({"model": "van-der-waals",
                                     "hamaker_constant": attractive}, rough(u0))))
    assert dry.summary["effects"]["interface"]["choice"] == "van-der-waals"
    t_wet, t_dry = arrival(wet.series, target), arrival(dry.series, target)
    assert t_dry < 0.9 * t_wet
    stress = lambda h: float(contact(h, u0)) + attractive / (6 * math.pi * h ** 3)  # noqa: E731
    assert t_dry == pytest.approx(reference_time(stress, target), rel=1e-2)
    assert t_wet == pytest.approx(reference_time(lambda h: float(contact(h, u0)), target),
                                  rel=1e-2)


def test_an_attractive_film_with_nothing_to_stop_it_is_refused():
    scene = scene_from_dict(strip({"model": "van-der-waals", "hamaker_constant": -1e-20}))
    with pytest.raises(SceneError, match="interface.hamaker_constant"):
        resolve(scene)


def test_a_film_too_weak_to_matter_is_not_simulated():
    """Pi of a 1e-22 J film at the smooth film's end state is far below 1e-3 p0 at 1 s."""
    scene = scene_from_dict(strip({"model": "van-der-waals", "hamaker_constant": 1e-22}))
    scene.time.end = 1.0
    effect = resolve(scene).effects["interface"]
    assert effect["choice"] == "none" and "threshold" in effect["reason"]


JFD = re.compile(r"\|\|J - Jfd\|\|_F/\|\|J\|\|_F = ([0-9.eE+-]+)")


@pytest.mark.slow
@pytest.mark.parametrize("sets", [
    ['numerics.method="full"'],
    ['block.tilt="free"'],
    ['effects.block="compliant"', 'rubber.youngs_modulus="50 MPa"'],
], ids=["rigid", "rigid-free-tilt", "compliant"])
def test_every_structure_s_jacobian_with_the_film_matches_finite_differences(tmp_path, sets):
    """PETSc's ``-snes_test_jacobian`` at the first Newton iterates of a 5 nm film (Pi is
    0.4 p0 there, on a rough surface: the contact's and the film's derivatives both count)."""
    scene = tmp_path / "strip.toml"
    scene.write_text(
        "[geometry]\nkind = 'rectangle'\nlength = 2e-3\nwidth = 40e-3\n"
        "drained_sides = ['x-', 'x+']\n[rubber]\nyoungs_modulus = 5e6\npoisson_ratio = 0.5\n"
        "thickness = 6e-3\n[surface]\nmodel = 'exponential'\nbeta = 0.5\nu0 = 2e-9\n"
        "[fluid]\nviscosity = 1e-3\n[interface]\nmodel = 'van-der-waals'\n"
        "hamaker_constant = 1e-19\n[load]\nnominal_pressure = 1e5\n"
        "initial_separation = 5e-9\n[time]\nend = 1e-3\n[effects]\nblock = 'rigid'\n"
        "[numerics]\nmesh_size = 4\n")
    args = [a for s in sets for a in ("--set", s)]
    out = run_cli("run", str(scene), "-o", str(tmp_path / "out"), *args,
                  "--", "-snes_test_jacobian")
    assert out.returncode == 0, out.stderr
    ratios = [float(r) for r in JFD.findall(out.stdout + out.stderr)]
    assert len(ratios) >= 3
    assert max(ratios) < 1e-5
