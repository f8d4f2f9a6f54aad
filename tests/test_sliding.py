"""Sliding in the FE film (docs/sliding.md): the Couette flux term of treadsim/physics/film.py
in the rigid block model, against the closed forms of tests/pad_closed_forms.py.

The pad is a strip 25 mm along the sliding direction, drained at x- and x+ with its y sides
closed: the exact 1D problem of the closed forms. P1 converges at second order, so two meshes
(``mesh_size`` 2 and 1) give a Richardson value as well as the fine one.
"""

import functools

import numpy as np
import pytest
from scipy.optimize import curve_fit

import pad_closed_forms as cf
from sliding_cases import ETA, P0, U, W, WIDTH, steady_row, strip_scene, tilted_strip_scene

from treadsim.fem import MPI  # noqa: F401 - import order (treadsim.fem)
from treadsim.geometry import build_pad
from treadsim.physics.film import couette_flux, poiseuille_flux
from treadsim.problem import resolve
from treadsim.run import run_scene
from treadsim.scene import scene_from_dict

MESHES = (2.0, 1.0)


@functools.lru_cache(maxsize=None)
def _pad(mesh_size, shape_kind="tilt"):
    """One mesh per size (a tilt has no break, so every rise shares it)."""
    sc = strip_scene({"kind": shape_kind, "rise": 1e-5}, mesh_size=mesh_size)
    return build_pad(sc.geometry, sc.numerics, MPI.COMM_WORLD)


@pytest.mark.parametrize("xi", [1 / 4, 1 / 3, 1 / 2, 2.0, 3.0, 4.0])
def test_tilted_pad_normal_force_follows_eq12(xi):
    loads = []
    for ms in MESHES:
        sc, u, rise = tilted_strip_scene(xi, ms)
        row, _ = steady_row(sc, _pad(ms))
        loads.append(row["normal_force_n"] / WIDTH)
    g1, g0 = cf.gaps(u, rise)
    assert g1 / g0 == pytest.approx(xi, rel=1e-12)
    exact = cf.tilted_pad_load(ETA, U, W, g1, g0)
    coarse, fine = loads
    richardson = (4 * fine - coarse) / 3
    assert abs(fine / exact - 1) < 1e-3
    assert abs(richardson / exact - 1) < 1e-4
    assert abs(fine - exact) < abs(coarse - exact) / 3  # second order
    assert (fine < 0) == (xi < 1)


def test_pressure_is_proportional_to_eta_U_and_the_drag_is_the_closed_form():
    sc, u, rise = tilted_strip_scene(2.0, 1.0)
    row, film = steady_row(sc, _pad(1.0))
    scaled, _ = steady_row(tilted_strip_scene(2.0, 1.0, eta=2 * ETA, velocity=3 * U)[0], _pad(1.0))
    assert scaled["normal_force_n"] / row["normal_force_n"] == pytest.approx(6.0, rel=1e-10)
    assert scaled["max_fluid_pressure_pa"] / row["max_fluid_pressure_pa"] == \
        pytest.approx(6.0, rel=1e-10)
    g1, g0 = cf.gaps(u, rise)
    shear, drag = cf.tilted_pad_friction(ETA, U, W, g1, g0)
    assert row["friction_force_n"] / WIDTH == pytest.approx(drag, rel=1e-3)
    assert abs(row["friction_force_n"] / WIDTH / shear - 1) > 0.1  # the shear alone is not it
    assert row["friction_coefficient"] == pytest.approx(
        drag / cf.tilted_pad_load(ETA, U, W, g1, g0), rel=2e-3)


@pytest.mark.slow
def test_rayleigh_step_is_exact_on_a_mesh_with_a_line_at_the_step():
    sc = strip_scene({"kind": "step", "step_height": 10e-6, "step_length": 0.01})
    row, _ = steady_row(sc)
    exact = cf.rayleigh_step_load(ETA, U, 0.01, W - 0.01, 20e-6, 10e-6)
    assert row["normal_force_n"] / WIDTH == pytest.approx(exact, rel=1e-9)
    peak = cf.rayleigh_step_peak(ETA, U, 0.01, W - 0.01, 20e-6, 10e-6)
    assert row["max_fluid_pressure_pa"] == pytest.approx(peak, rel=1e-9)


@pytest.mark.slow
def test_tilt_flat_pad_load_and_its_larger_pressure_than_the_tilt_alone():
    shape = {"kind": "tilt-flat", "rise": 10e-6, "flat_length": 0.01}
    loads = [steady_row(strip_scene(shape, mesh_size=ms))[0]["normal_force_n"] / WIDTH
             for ms in MESHES]
    exact = cf.tilt_flat_load(ETA, U, W - 0.01, 0.01, 10e-6, 10e-6)
    assert abs((4 * loads[1] - loads[0]) / 3 / exact - 1) < 1e-4
    flat_land, _ = steady_row(strip_scene(shape))
    tilt_alone, _ = steady_row(strip_scene({"kind": "tilt", "rise": 10e-6}), _pad(2.0))
    assert flat_land["max_fluid_pressure_pa"] > 1.2 * tilt_alone["max_fluid_pressure_pa"]


@pytest.mark.slow
def test_force_control_settles_at_g0_and_relaxes_at_the_rate_of_the_pad_ode():
    """Held level at p0: u -> u* of eq. (12) at the load, u - u* ~ exp(-lambda t)."""
    rise = 20e-6
    u_star = cf.equilibrium_gap(ETA, U, W, P0, rise)
    lam = cf.relaxation_rate(ETA, U, W, P0, rise)
    settled, rates = [], []
    for ms in MESHES:
        sc = strip_scene({"kind": "tilt", "rise": rise}, mode="force", u=1.2 * u_star,
                         mesh_size=ms, start=0.0, time=(1e-3, 10 / lam), tol=1e-5)
        series = run_scene(sc, None, MPI.COMM_WORLD, [], progress=False).series
        t, u = series["time_s"], series["separation_m"] / u_star
        late = t > 3 / lam
        (u_inf, _, rate), _ = curve_fit(lambda t, a, b, k: a + b * np.exp(-k * t), t[late],
                                        u[late], p0=(1.0, 0.2, lam))
        settled.append(u_inf)
        rates.append(rate)
    assert abs(settled[1] - 1) < 1e-3
    assert abs((4 * settled[1] - settled[0]) / 3 - 1) < 1e-4
    assert rates[1] == pytest.approx(lam, rel=1e-2)


@pytest.mark.slow
def test_a_flat_block_sliding_on_a_uniform_film_squeezes_as_standing_still():
    """The Couette flux of a uniform film is divergence-free: the same u(t) to 1e-8."""
    from treadsim.solvers.integrate import integrate
    from treadsim.solvers.rigid import RigidFilm
    from treadsim.solvers.stepping import StepControl

    sc = scene_from_dict({"geometry": {"kind": "rectangle", "length": W, "width": 0.01,
                                       "drained_sides": ["x-", "x+", "y-"]},
                          "surface": {"model": "smooth"}, "fluid": {"viscosity": ETA},
                          "effects": {"block": "rigid"}, "numerics": {"mesh_size": 4.0}})
    pad = build_pad(sc.geometry, sc.numerics, MPI.COMM_WORLD)
    closures = resolve(sc).closures
    couette = functools.partial(couette_flux, velocity=0.05, start=0.0)
    series = []
    for fluxes in ([poiseuille_flux], [poiseuille_flux, couette]):
        film = RigidFilm(pad, closures, ETA, P0, 1, fluxes=fluxes)
        levels = []
        integrate(film, 100e-6, 1e-6, 1e3, [], StepControl(tolerance=1e-4), levels.append)
        series.append(np.array([(lv.t, lv.u) for lv in levels]))
    standing, sliding = series
    assert standing.shape == sliding.shape and standing.shape[0] > 50
    assert np.max(np.abs(sliding[:, 0] / standing[:, 0] - 1)) < 1e-9
    assert np.max(np.abs(sliding[:, 1] / standing[:, 1] - 1)) < 1e-8
    assert standing[-1, 1] < 0.1 * standing[0, 1]


@pytest.mark.slow
def test_a_sliding_run_writes_its_columns_summary_and_plots(tmp_path):
    """Gap control: nothing before the start (no squeeze), the start hit exactly, then the
    steady eq. (12) pad at once; the steps after it are L/U / 20."""
    sc, u, rise = tilted_strip_scene(2.0, 2.0, start=2.0, time=(1e-2, 60.0))
    result = run_scene(sc, tmp_path, MPI.COMM_WORLD, [], progress=False)
    s, summary = result.series, result.summary
    t = s["time_s"]
    assert 2.0 in t.tolist()
    before, after = t <= 2.0, t > 2.0
    g1, g0 = cf.gaps(u, rise)
    load = cf.tilted_pad_load(ETA, U, W, g1, g0) * WIDTH
    assert np.max(np.abs(s["normal_force_n"][before])) < 1e-8 * load  # round-off of u only
    assert np.allclose(s["sliding_distance_m"], U * np.maximum(t - 2.0, 0.0), rtol=1e-12)
    assert np.max(np.diff(t[after])) <= W / U / 20 * (1 + 1e-9)
    assert np.allclose(s["normal_force_n"][after], load, rtol=2e-3)
    assert np.all(s["cavitated_area_ratio"] == 0.0)
    assert np.all(s["min_fluid_pressure_pa"][after] >= -1e-9 * load)
    sliding = summary["sliding"]
    assert sliding["velocity_m_s"] == U and sliding["start_s"] == 2.0
    mu = s["friction_coefficient"][-1]
    assert sliding["steady"]["friction_coefficient"] == mu
    assert sliding["steady"]["separation_m"] == pytest.approx(u, rel=1e-12)
    assert 0 < sliding["distance_to_steady_friction_m"] <= W / 20 * (1 + 1e-9)
    assert summary["effects"]["sliding"]["choice"] == "couette"
    for name in ("friction.png", "centre_line.png", "timeseries.csv", "summary.json"):
        assert (tmp_path / name).stat().st_size > 0


def test_the_snapshot_gap_is_u_plus_the_shape():
    from treadsim.physics.shape import shape_height

    sc, u, rise = tilted_strip_scene(2.0, 2.0)
    _, film = steady_row(sc, _pad(2.0))
    gap = film.fields(None)["gap"]
    x = film.V.tabulate_dof_coordinates()[:, 0]
    assert np.allclose(gap.x.array, u + shape_height(sc.geometry, x), rtol=1e-12)


def test_issue23_item14_no_friction_before_the_start_and_no_steady_distance_while_rising(
        tmp_path):
    """Block1 rigid on the tile in glycerol, 10 s wait, 55 mm at 1 mm/s (studies/README.md):
    the friction still rises at 55 mm, so summary.json says steady_reached false and gives no
    distance (it said 48.75 mm); friction_coefficient is empty up to the start."""
    import csv
    import json

    from conftest import SCENES, run_cli

    out = tmp_path / "out"
    r = run_cli("run", SCENES / "protocol_block1.toml", "--set", 'fluid.viscosity="1.4 Pa*s"',
                "-o", out)
    assert r.returncode == 0, r.stderr
    sliding = json.loads((out / "summary.json").read_text())["sliding"]
    assert sliding["steady_reached"] is False
    assert sliding["distance_to_steady_friction_m"] is None
    assert sliding["steady"]["friction_coefficient"] == pytest.approx(0.149, rel=0.01)
    with open(out / "timeseries.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    before = [row for row in rows if float(row["time_s"]) <= 10.0]
    after = [row for row in rows if float(row["time_s"]) > 10.0]
    assert before and after
    assert all(row["friction_coefficient"] == "" for row in before)
    assert all(float(row["friction_coefficient"]) > 0 for row in after)
