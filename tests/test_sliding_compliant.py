"""The compliant (Winkler) layer under sliding (issue 14, docs/sliding.md): the Couette flux
advects the layer's gap, upwinded by streamline diffusion in solvers/compliant.py.

The strip is tests/compliant_cases.py's, 25 mm along x and 5 mm wide, drained at x- and x+
only (nearly the 1D problem), on a coarse mesh.
"""

import csv
import dataclasses
import json

import numpy as np
import pytest

import pad_closed_forms as cf
from compliant_cases import P0, compliant_scene
from sliding_cases import ETA, L, STRIP, U, W, WIDTH, compliant_strip_run as strip_run, strip_scene

from treadsim.fem import MPI  # noqa: F401 - import order (treadsim.fem)
from treadsim.run import run_scene
from treadsim.solvers.blocks import SLIDING_COLUMNS



@pytest.mark.slow
def test_sliding_thins_the_mean_film_faster_than_standing_still_and_writes_its_columns(
        tmp_path):
    sliding = strip_run(tmp_path / "slide")
    standing = strip_run(velocity=0.0)
    assert sliding.series["time_s"][-1] == pytest.approx(standing.series["time_s"][-1])
    u_slide, u_stand = sliding.series["separation_m"], standing.series["separation_m"]
    # the same squeeze until the start, then sliding scrapes the pocket out
    waited = [np.searchsorted(r.series["time_s"], 1.0) for r in (sliding, standing)]
    assert sliding.series["time_s"][waited[0]] == standing.series["time_s"][waited[1]] == 1.0
    assert u_slide[waited[0]] == pytest.approx(u_stand[waited[1]], rel=1e-12)
    assert u_slide[-1] < 0.8 * u_stand[-1]
    # the fluid the Couette flux brings in and carries out is counted: the volume closes
    assert sliding.summary["compliant"]["max_volume_balance_error"] < 1e-9
    out = tmp_path / "slide"
    with open(out / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert set(SLIDING_COLUMNS) <= set(rows[0])
    last = rows[-1]
    assert float(last["sliding_distance_m"]) == pytest.approx(L, rel=1e-9)
    # F_N: the film and the contact carry the load the plate puts on them
    assert float(last["normal_force_n"]) == pytest.approx(P0 * 0.025 * 0.005, rel=1e-6)
    assert float(last["friction_force_n"]) > 0  # the substrate drags the block along +x
    summary = json.loads((out / "summary.json").read_text())
    assert summary["sliding"]["velocity_m_s"] == U
    assert (out / "friction.png").stat().st_size > 0
    assert (out / "centre_line.png").stat().st_size > 0


def test_the_pressure_stays_non_negative_at_a_high_peclet_number():
    """A smooth layer in glycerol sliding at 1 m/s: U L / (k p0 / h) ~ 1e5. In the
    Winkler-plus-Couette estimate the pressure is positive (a local layer makes no suction);
    without the streamline diffusion this run undershoots to -290 kPa within 0.15 L and
    fails (docs/sliding.md)."""
    result = strip_run(velocity=1.0, start=1e-3, duration=0.5 * L / 1.0,
                       surface={"model": "smooth"}, effects={"block": "compliant"},
                       fluid={"viscosity": 1.4},
                       load={"nominal_pressure": P0, "initial_separation": "10 um"})
    s = result.series
    slid = s["sliding_distance_m"] > 0
    assert s["sliding_distance_m"][-1] == pytest.approx(0.5 * L, rel=1e-9)
    peclet = 1.0 * L * 12 * 1.4 / (s["separation_m"][-1] ** 2 * P0)
    assert peclet > 1e4
    assert np.min(s["min_fluid_pressure_pa"][slid]) >= -1e-6 * P0
    assert np.max(s["max_fluid_pressure_pa"][slid]) < 1.2 * P0


@pytest.mark.slow
def test_gap_control_of_a_stiff_layer_carries_the_rigid_pads_eq12_load():
    """load.mode = 'gap': the plate held where the unloaded layer lies 10 um above the
    substrate; a stiff layer (deflection p h0 / E_eff ~ 1e-11 m) carries eq. (12)'s normal
    force as the held rigid pad does; the real layer (5 MPa) deflects away from its wedge
    pressure and carries far less."""
    sc = strip_scene({"kind": "tilt", "rise": 10e-6}, mode="gap", u=10e-6, start=1.0,
                     time=(0.5, 2.0))
    exact = cf.tilted_pad_load(ETA, U, W, 20e-6, 10e-6) * WIDTH
    rigid = run_scene(sc, None, MPI.COMM_WORLD, [], progress=False).series
    layer = dataclasses.replace(sc, effects=dataclasses.replace(sc.effects, block="compliant"))
    stiff, soft = (run_scene(layer, None, MPI.COMM_WORLD, [], progress=False,
                             modulus_scale=scale).series for scale in (1e5, 1.0))
    assert stiff["normal_force_n"][-1] == pytest.approx(exact, rel=1e-3)
    assert stiff["normal_force_n"][-1] == pytest.approx(rigid["normal_force_n"][-1], rel=1e-3)
    assert stiff["separation_m"][-1] == pytest.approx(10e-6, rel=1e-4)
    assert 0 < soft["normal_force_n"][-1] < 0.1 * exact
    assert np.all(stiff["normal_force_n"][stiff["time_s"] <= 1.0] < 1e-6 * exact)


@pytest.mark.slow
def test_a_stiff_cavitating_layer_held_at_a_gap_is_the_crowned_pads_swift_stieber_film():
    """Mass-conserving cavitation in the layer (p_cav = 0): a stiff layer held 2 um over the
    crowned strip slides into the rigid pad's steady film: the same cavitated area, the load
    of the Swift-Stieber closed form (the lumped quadrature's h^3 costs 1.3 % at this mesh),
    no suction, and the volume balance of the stored theta h closes."""
    from sliding_cases import CROWN_GAP, CROWN_RADIUS, cavitating_strip_scene

    sc = cavitating_strip_scene({"kind": "crown", "crown_radius": CROWN_RADIUS}, CROWN_GAP,
                                0.0, 2.0, time=(1e-2, 1.0 + 3 * W / U))
    rigid = run_scene(sc, None, MPI.COMM_WORLD, [], progress=False).series
    layer = dataclasses.replace(sc, effects=dataclasses.replace(sc.effects, block="compliant"))
    s = run_scene(layer, None, MPI.COMM_WORLD, [], progress=False, modulus_scale=1e5).series
    _, load = cf.crown_swift_stieber(ETA, U, CROWN_RADIUS, CROWN_GAP, W / 2)
    assert s["normal_force_n"][-1] == pytest.approx(load * WIDTH, rel=2e-2)
    assert s["cavitated_area_ratio"][-1] == pytest.approx(rigid["cavitated_area_ratio"][-1],
                                                          abs=1e-9)
    assert s["cavitated_area_ratio"][-1] > 0.4
    assert np.min(s["min_fluid_pressure_pa"]) > -1e-9 * np.max(s["max_fluid_pressure_pa"])
    assert np.max(s["volume_balance_error"]) < 1e-9
