"""The reduced method's ODE in u (``solvers/reduced.integrate``): monotone, >= 0 pressures,
and the same u(t) as an independent tight Radau solve and the smooth closed form."""

import csv
import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import SCENES, run_cli
from treadsim.fem import MPI
from treadsim.physics.closures import equilibrium_separation
from treadsim.geometry import build_pad
from treadsim.problem import resolve
from treadsim.scene import load_scene
from treadsim.solvers.reduced import ResistanceTable, integrate


def _rows(folder):
    with open(folder / "timeseries.csv", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow
def test_item10_squeeze_to_equilibrium_is_monotone_with_fluid_pressure_nonnegative(tmp_path):
    """Block1 run to 1e7 s reaches its equilibrium (u - u_eq < 1e-6 u_eq): u never rises and
    the fluid pressure never turns negative (before: rises of 2e-5, p_fluid down to -1.5 Pa)."""
    out = tmp_path / "run"
    r = run_cli("run", SCENES / "block1.toml", "--set", 'time.end="1e7 s"', "-o", out)
    assert r.returncode == 0, r.stderr
    rows = _rows(out)
    u = np.array([float(x["separation_m"]) for x in rows])
    p = np.array([float(x["fluid_pressure_pa"]) for x in rows])
    u_eq = json.loads((out / "summary.json").read_text())["equilibrium"]["separation_m"]
    assert np.all(np.diff(u) <= 0.0)
    assert np.all(p >= 0.0) and p[0] == pytest.approx(1.6e5, rel=1e-9)
    assert u[-1] >= u_eq and u[-1] / u_eq - 1.0 < 1e-6


def _pieces(scene):
    pad = build_pad(scene.geometry, scene.numerics, MPI.COMM_WORLD)
    table = ResistanceTable(pad, scene.numerics.element_degree)
    return pad, table, resolve(scene).closures


def _integrate(scene, pad, table, closures):
    s = scene
    return integrate(table, closures, nominal_pressure=s.load.nominal_pressure,
                     block_area=pad.block_area, viscosity=s.fluid.viscosity,
                     initial_separation=s.load.initial_separation, start=s.time.start,
                     end=s.time.end, rtol=s.numerics.time_tolerance,
                     table_tolerance=s.numerics.table_tolerance,
                     table_points=s.numerics.table_points)


@pytest.mark.parametrize("u0", [pytest.param("100 um", marks=pytest.mark.slow), "0.3 um"])
def test_item10_quadrature_matches_a_tight_radau_solution(u0):
    """Closing (100 um) and opening (0.3 um < u_eq = 1.52 um) Block1 films to 1e7 s: u(t) at
    the default tolerance within 1e-6 of Radau at rtol 1e-12 written here, in linear time."""
    scene = load_scene(SCENES / "block1.toml", ['time.end="1e7 s"',
                                                f'load.initial_separation="{u0}"'])
    pad, table, closures = _pieces(scene)
    res = _integrate(scene, pad, table, closures)
    p0, area, eta = scene.load.nominal_pressure, pad.block_area, scene.fluid.viscosity
    G = float(table(1e-4)[0])  # no resolved channel: G does not depend on u

    def rate(t, y):
        u = np.array([y[0]])
        return [-(p0 - closures.contact_pressure(u)[0]) * area * y[0] ** 3
                * closures.flow_factor(u)[0] / (12 * eta * G)]

    ref = solve_ivp(rate, (0.0, scene.time.end), [scene.load.initial_separation],
                    method="Radau", rtol=1e-12, atol=1e-22, t_eval=res["time_s"])
    assert ref.success
    u_eq = equilibrium_separation(closures.contact_pressure, p0)
    u = res["separation_m"]
    assert np.max(np.abs(u / ref.y[0] - 1.0)) < 1e-6
    steps = np.diff(u)
    assert np.all(steps <= 0.0) if u[0] > u_eq else np.all(steps >= 0.0)
    assert np.all(res["rate_m_per_s"] * (u_eq - u) >= 0.0)  # towards equilibrium, always


def test_item10_smooth_squeeze_follows_the_closed_form():
    """No contact law: du/dt = -c u^3 with c = p0 A / (12 eta G), so 1/u^2 = 1/u0^2 + 2 c t."""
    scene = load_scene(SCENES / "block1.toml", ['surface={model="smooth"}'])
    pad, table, closures = _pieces(scene)
    res = _integrate(scene, pad, table, closures)
    G = float(table(1e-4)[0])
    c = scene.load.nominal_pressure * pad.block_area / (12 * scene.fluid.viscosity * G)
    t = res["time_s"]
    exact = (scene.load.initial_separation ** -2 + 2 * c * t) ** -0.5
    assert np.max(np.abs(res["separation_m"] / exact - 1.0)) < 1e-6
    assert np.all(np.diff(res["separation_m"]) < 0.0)
    assert res["rate_m_per_s"] == pytest.approx(-c * exact**3, rel=1e-5)
    assert math.isclose(t[-1], scene.time.end)
