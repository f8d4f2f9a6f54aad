"""The free tilt of a rigid block (``block.tilt = "free"``, docs/sliding.md): the plate's
rotation about y as an unknown with the moment balance about the pivot, against the plane
pivoted slider of tests/pad_closed_forms.py, its shift by the friction's moment, and the
stationary null case.

The pad is the strip of tests/sliding_cases.py (25 mm along the sliding direction, drained at
x- and x+, its y sides closed: the exact 1D problem), flat, under force control. A steady
state is reached by implicit Euler steps of growing length (pseudo-transient continuation,
the last one 1e8 times the time), each from the previous.
"""

import dataclasses

import numpy as np
import pytest

import pad_closed_forms as cf
from sliding_cases import ETA, NO_LEVER, P0, U, W, steady_pivoted_slider, strip_scene

from treadsim.fem import MPI  # noqa: F401 - import order (treadsim.fem)
from treadsim.problem import resolve
from treadsim.run import run_scene
from treadsim.scene import scene_from_dict

@pytest.mark.parametrize("pivot_fraction", [0.55, 0.62])
def test_a_free_tilt_settles_where_the_centre_of_pressure_is_the_pivot(pivot_fraction):
    xi, g0 = cf.pivoted_slider(ETA, U, W, P0, pivot_fraction * W)
    assert cf.centre_of_pressure(xi) == pytest.approx(pivot_fraction, rel=1e-12)
    coarse, fine = (steady_pivoted_slider(pivot_fraction, NO_LEVER, ms) for ms in (2.0, 1.0))
    assert abs(fine[0] / xi - 1) < 5e-4 and abs(fine[1] / g0 - 1) < 5e-4
    assert abs((4 * fine[0] - coarse[0]) / 3 / xi - 1) < 5e-5  # second order: Richardson
    assert abs(fine[0] - xi) < abs(coarse[0] - xi) / 3
    film = fine[2]
    assert film.state()[1] > 0  # the leading (x-) edge up: a converging film carries p0
    row = film.row(type("Level", (), {"t": 1.5, "u": film.state()})())
    assert row["normal_force_n"] == pytest.approx(P0 * film.block_area, rel=1e-9)
    assert row["tilt_rad"] == pytest.approx(film.state()[1] / W, rel=1e-12)
    assert row["smallest_gap_m"] == pytest.approx(fine[1], rel=1e-9)


@pytest.mark.parametrize("lever", [6e-3, 0.05])
def test_the_friction_moment_lowers_the_leading_edge_by_the_closed_form_shift(lever):
    """The drag acting ``lever`` below the plate moves the pressure centre ``lever mu`` ahead
    of the pivot: xi falls by the closed form's amount (the mesh errors of both cancel)."""
    xi0, _ = cf.pivoted_slider(ETA, U, W, P0, 0.58 * W)
    xi, _ = cf.pivoted_slider(ETA, U, W, P0, 0.58 * W, lever)
    without = steady_pivoted_slider(0.58, NO_LEVER, 1.0)[0]
    with_friction, _, film = steady_pivoted_slider(0.58, lever, 1.0)
    assert xi < xi0
    assert (with_friction - without) / (xi - xi0) == pytest.approx(1.0, rel=1e-2)
    assert abs(with_friction / xi - 1) < 5e-4


def test_a_cavitating_free_tilt_settles_as_the_full_film_where_nothing_cavitates():
    """The converging pivoted pad keeps p >= 0: with mass-conserving cavitation (p_cav = 0,
    theta's history on the tilted gap) it settles at the full film's xi, theta = 1."""
    full = steady_pivoted_slider(0.58, NO_LEVER, 2.0)
    xi, g0, film = steady_pivoted_slider(0.58, NO_LEVER, 2.0, cavitation="mass-conserving")
    assert xi == pytest.approx(full[0], rel=1e-9) and g0 == pytest.approx(full[1], rel=1e-9)
    assert film.cavitated_area_ratio() == 0.0


def _squeeze(tilt):
    """A flat smooth strip drained on all four sides, squeezed (no sliding), full method."""
    sc = scene_from_dict({"geometry": {"kind": "rectangle", "length": W, "width": 0.01},
                          "surface": {"model": "smooth"}, "fluid": {"viscosity": ETA},
                          "block": {"tilt": tilt}, "effects": {"block": "rigid"},
                          "numerics": {"mesh_size": 4.0, "method": "full"},
                          "time": {"end": 1e3}})
    return run_scene(sc, None, MPI.COMM_WORLD, [], progress=False)


def test_a_free_tilt_standing_still_stays_level_and_squeezes_as_the_held_plate():
    held, free = _squeeze("held").series, _squeeze("free").series
    assert free["separation_m"][-1] < 0.01 * free["separation_m"][0]
    assert len(held["time_s"]) == len(free["time_s"])
    # the tilt's share in the error norm moves the steps by ~2e-6 (of the time): u(t) agrees
    # to the same order, far below the time tolerance 1e-4
    assert np.max(np.abs(free["time_s"] / held["time_s"] - 1)) < 1e-5
    assert np.max(np.abs(free["separation_m"] / held["separation_m"] - 1)) < 1e-5
    # the tilt stays at the mesh's asymmetry: its rise below 1e-5 of the film
    assert np.max(np.abs(free["tilt_rad"] * W / free["separation_m"])) < 1e-5
    assert np.allclose(free["smallest_gap_m"], free["separation_m"], rtol=1e-5)


def test_a_free_tilt_is_the_full_method_and_makes_sliding_couette():
    sc = strip_scene({"kind": "flat"}, mode="force", block={"tilt": "free"})
    effects = resolve(sc).effects
    assert effects["tilt"]["choice"] == "free"
    assert effects["tilt"]["numbers"]["pivot_x_m"] == pytest.approx(W / 2)
    assert effects["sliding"]["choice"] == "couette" and effects["method"]["choice"] == "full"


def _pivoted_slide(block, modulus_scale=1.0):
    """The pivoted strip (a = 0.58) sliding from t = 5 s to 30 s under force control."""
    sc = strip_scene({"kind": "flat"}, mode="force", u=10e-6, start=5.0, time=(1e-3, 30.0),
                     mesh_size=4.0, block={"tilt": "free", "pivot_offset": 0.08 * W})
    sc = dataclasses.replace(sc, effects=dataclasses.replace(sc.effects, block=block))
    return run_scene(sc, None, MPI.COMM_WORLD, [], progress=False,
                     modulus_scale=modulus_scale).series


@pytest.mark.slow
def test_a_stiff_compliant_layer_tilts_as_the_rigid_block():
    """The Winkler layer's free tilt tends to the rigid block's as the layer stiffens (its
    deflection p0 h0 / E_eff from 2e-8 to 2e-10 m against a film of 8 um): the change falls
    tenfold per decade of stiffness, to a limit within the two discretizations' difference
    (the layer's lumped quadrature against the rigid film's exact one on this coarse mesh,
    0.4 %); its mean film is the rigid u at the pivot plus the tilt's mean, 0.08 rho."""
    rigid = _pivoted_slide("rigid")
    tilt, rise = rigid["tilt_rad"][-1], rigid["tilt_rad"][-1] * W
    mean_gap = rigid["separation_m"][-1] + 0.08 * rise
    layers = [_pivoted_slide("compliant", scale) for scale in (1e4, 1e5, 1e6)]
    tilts = [layer["tilt_rad"][-1] / tilt - 1 for layer in layers]
    assert abs(tilts[2] - tilts[1]) < 0.15 * abs(tilts[1] - tilts[0])
    assert abs(tilts[2]) < 5e-3 and tilt > 0
    assert layers[2]["separation_m"][-1] == pytest.approx(mean_gap, rel=5e-3)


@pytest.mark.slow
def test_a_free_tilt_whose_pivot_separation_goes_below_zero_reports_its_milestones(tmp_path):
    """A machined 20 um rise under a free tilt: the plate tilts against the rise, so the
    separation at the pivot passes zero while the smallest gap stays open. The run ends, and
    the arrivals at 1 um and 50 nm are the crossings of the time series itself: log in time,
    log in the separation, linear in it over a step that ends below zero (the 50 nm one)."""
    import csv
    import json
    import math

    from conftest import run_cli

    out = tmp_path / "run"
    r = run_cli("-q", "run", "studies/scenes/block1_tilted_sliding.toml", "-o", out,
                "--set", 'block.tilt="free"', "--set", 'effects.cavitation="none"',
                "--set", "numerics.mesh_size=2", "--set", "time.end=20",
                "--set", "time.outputs=[]", "--set", 'time.milestones=["1 um", "50 nm"]')
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(out / "timeseries.csv")))
    t = [float(r["time_s"]) for r in rows]
    u = [float(r["separation_m"]) for r in rows]
    assert min(u) < 0 < min(float(r["smallest_gap_m"]) for r in rows)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    for level, key in ((1e-6, "1e-06"), (5e-8, "5e-08")):
        i = next(k for k in range(1, len(u)) if u[k - 1] > level >= u[k])
        assert (u[i] <= 0) == (level == 5e-8)
        if u[i] > 0:
            s = math.log(level / u[i - 1]) / math.log(u[i] / u[i - 1])
        else:
            s = (level - u[i - 1]) / (u[i] - u[i - 1])
        expected = math.exp((1 - s) * math.log(t[i - 1]) + s * math.log(t[i]))
        assert summary["milestones"]["separation"][key] == pytest.approx(expected, rel=1e-12)


def test_a_free_tilt_of_a_viscous_film_takes_its_first_step_at_the_default_start():
    """Block1's scene cut to 12 x 200 mm, smooth, in a 14 Pa s oil, free to tilt about its
    centre: at the default start (1 us) the film rows' pressure terms are ~1e-10 of the
    force and moment rows' entries in their columns, and MUMPS's threshold pivoting ran out
    of workspace at every step size ("no time step possible at t = 1e-06 s", SNES reason
    -100; it ran from time.start = 1e-5). Now the factor made after the first failure takes
    the matching (``options.AFTER_FAILED_FACTOR``): one rejected attempt, then it squeezes
    level as the closed form ``u = (u0^-2 + 2 p0 t / (12 eta <psi>))^(-1/2)`` to the default
    mesh's 0.6 %."""
    from pathlib import Path

    from treadsim.physics.drainage import mean_psi_rectangle
    from treadsim.scene import load_scene

    eta, p0, u0 = 14.0, 0.16e6, 100e-6
    sc = load_scene(Path(__file__).parents[1] / "studies/scenes/block1.toml", [
        'geometry.length="12 mm"', 'geometry.width="200 mm"', 'surface={model="smooth"}',
        f"fluid.viscosity={eta}", 'block.tilt="free"', "time.end=100", "time.outputs=[]",
        "time.milestones=[]"])
    result = run_scene(sc, None, MPI.COMM_WORLD, [], progress=False)
    assert result.summary["rejected_steps"]["solve"] <= 1
    s = result.series
    t, u = s["time_s"], s["separation_m"]
    closed = (u0**-2 + 2 * p0 * t / (12 * eta * mean_psi_rectangle(12e-3, 200e-3))) ** -0.5
    assert np.max(np.abs(u / closed - 1)) < 6e-3
    assert u[-1] < 0.1 * u0
    assert np.max(np.abs(s["tilt_rad"] * 12e-3 / u)) < 1e-3


def test_issue23_item12_a_pivot_offset_with_a_held_tilt_is_one_warning_line():
    from conftest import SCENES, run_cli

    block1 = SCENES / "block1.toml"
    r = run_cli("plan", block1, "--set", 'block.pivot_offset="3 mm"')
    assert r.returncode == 0 and r.stderr.strip().splitlines() == [
        "treadsim plan: warning: block.pivot_offset = 0.003 m is not used: block.tilt = "
        "'held' keeps the plate level (the pivot is a free tilt's)"], r.stderr
    free = run_cli("plan", block1, "--set", 'block.pivot_offset="3 mm"', "--set",
                   'block.tilt="free"')
    assert free.returncode == 0 and free.stderr == "", free.stderr
