"""The paper's sliding protocol (section 4.1): wait, then slide; the friction metrics of
summary.json's ``sliding`` section and of the studies (docs/outputs.md, "Friction against
sliding distance"), checked against closed forms, and the waiting time's effect."""

import math
from pathlib import Path

import numpy as np
import pytest
from sliding_cases import compliant_strip_run

from treadsim.fem import MPI  # noqa: F401 - import order (treadsim.fem)
from treadsim.outputs.run_output import (INITIAL_SLOPE_DISTANCE, STEADY_FRICTION_BAND,
                                         STEADY_SPAN_FRACTION, friction_metrics)
from treadsim.run import run_scene
from treadsim.scene import scene_from_dict
from treadsim.study import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def test_the_metrics_of_a_linear_rise_to_a_plateau():
    """mu = a + b x up to X, then a + b X: every metric in closed form. Two standing samples
    (distance 0) come first and are ignored."""
    a, b, X = 0.2, 20.0, 0.02  # mu, 1/m, m
    x = np.concatenate([[0.0, 0.0], np.linspace(1e-4, 0.055, 551)])
    mu = np.where(x < X, a + b * x, a + b * X)
    mu[:2] = 0.05  # standing: contact friction only
    m = friction_metrics(x.tolist(), mu.tolist())
    assert m["break_loose_friction_coefficient"] == pytest.approx(a + b * 1e-4, rel=1e-12)
    assert m["initial_friction_slope_per_m"] == pytest.approx(b, rel=1e-10)
    assert m["friction_coefficient"] == pytest.approx(a + b * X, rel=1e-12)
    # within 5 % of the plateau from a + b x = (1 - band)(a + b X) on: the first sample past it
    threshold = ((1 - STEADY_FRICTION_BAND) * (a + b * X) - a) / b
    expected = x[x >= threshold - 1e-15][0]
    assert m["distance_to_steady_friction_m"] == pytest.approx(expected, rel=1e-12)
    assert threshold <= m["distance_to_steady_friction_m"] < threshold + 1e-4
    assert m["steady_reached"] is True


def test_issue23_item14_a_friction_still_rising_at_the_end_has_not_reached_steady():
    """Block1's rigid glycerol case after 10 s (studies/README.md): mu rises from 0.04 to 0.149
    over 55 mm; within 5 % of the end value only from 48.75 mm on, the last 11 % of the slide
    (less than STEADY_SPAN_FRACTION): not steady, no distance (it was the run's length). The
    plateau's twin, entering the band at 30 % of the slide, is steady."""
    from treadsim.outputs.run_output import STEADY_SPAN_FRACTION

    x = np.linspace(1e-5, 0.055, 45)
    m = friction_metrics(x.tolist(), (0.04 + 2.0 * x).tolist())
    assert m["steady_reached"] is False and m["distance_to_steady_friction_m"] is None
    assert m["friction_coefficient"] == pytest.approx(0.15)
    plateau = np.minimum(0.04 + 2.0 * x, 0.04 + 2.0 * 0.3 * 0.055 / (1 - STEADY_FRICTION_BAND))
    m = friction_metrics(x.tolist(), plateau.tolist())
    assert m["steady_reached"] is True and 0.015 < m["distance_to_steady_friction_m"] < 0.0165
    assert STEADY_SPAN_FRACTION == 0.25


def test_the_metrics_of_a_short_flat_and_a_falling_run():
    """Steady at once (water): the distance is the first sample's; shorter than 5 mm: no
    slope; a friction that falls (glycerol after a long wait) has a negative slope; no
    friction coefficient: every metric None."""
    x = [0.0, 1e-6, 1e-3, 2e-3, 3e-3]
    m = friction_metrics(x, [0.1, 0.5, 0.5, 0.5, 0.5])
    assert m["distance_to_steady_friction_m"] == 1e-6 and m["steady_reached"] is True
    assert m["initial_friction_slope_per_m"] is None
    x = np.linspace(1e-5, 0.01, 100)
    m = friction_metrics(x.tolist(), (0.5 - 3.0 * x).tolist())
    assert m["initial_friction_slope_per_m"] == pytest.approx(-3.0, rel=1e-10)
    assert all(v is None for v in friction_metrics([0.0, 1e-3], [None, None]).values())


ETA, U, P0, W, U0, T0, START, SLID = 1.4, 1e-3, 0.16e6, 0.025, 100e-6, 1e-6, 10.0, 0.03


def _smooth_strip_film(t):
    """The smooth rigid strip drained at x = +-W/2 (eq. (10)): u(t), m, from U0 at T0."""
    return 1.0 / np.sqrt(1.0 / U0**2 + 2.0 * P0 * (t - T0) / (ETA * W**2))


def test_a_smooth_rigid_strip_sliding_has_the_closed_form_metrics():
    """A flat smooth rigid strip keeps squeezing while it slides (the Couette flux is
    divergence-free) and feels only the Couette drag: mu(t) = eta U / (p0 u(t)), u(t) from
    eq. (10). Break-loose, slope, steady friction and the distance to it against that."""
    sc = scene_from_dict({
        "geometry": {"kind": "rectangle", "length": W, "width": 0.002,
                     "drained_sides": ["x-", "x+"]},
        "surface": {"model": "smooth"}, "fluid": {"viscosity": ETA},
        "load": {"nominal_pressure": P0, "initial_separation": U0},
        "sliding": {"velocity": U, "start": START},
        "effects": {"block": "rigid"}, "numerics": {"mesh_size": 2.0},
        "time": {"start": T0, "end": START + SLID / U}})
    result = run_scene(sc, None, MPI.COMM_WORLD, [], progress=False)
    assert result.summary["effects"]["sliding"]["choice"] == "uniform"
    sliding = result.summary["sliding"]
    x = result.series["sliding_distance_m"]
    mu_of = lambda d: ETA * U / (P0 * _smooth_strip_film(START + d / U))  # noqa: E731
    x1 = x[x > 0][0]
    assert x1 < 1e-5  # the break-loose sample is within 10 um of the onset
    assert sliding["break_loose_friction_coefficient"] == pytest.approx(mu_of(x1), rel=1e-4)
    x5 = INITIAL_SLOPE_DISTANCE
    assert sliding["initial_friction_slope_per_m"] == pytest.approx(
        (mu_of(x5) - mu_of(x1)) / (x5 - x1), rel=2e-3)
    final = mu_of(SLID)
    assert sliding["steady"]["friction_coefficient"] == pytest.approx(final, rel=1e-4)
    # mu grows like sqrt(t): within the band from (1 - band)^2 t_end on (u0 term kept), the
    # last 13 % of the slide: still rising, not steady
    inv_u2 = ((1 - STEADY_FRICTION_BAND) * final * P0 / (ETA * U))**2  # 1/u^2 there
    t_star = T0 + (inv_u2 - 1.0 / U0**2) * ETA * W**2 / (2.0 * P0)
    assert 0.12 < 1 - U * (t_star - START) / SLID < STEADY_SPAN_FRACTION
    assert sliding["steady_reached"] is False
    assert sliding["distance_to_steady_friction_m"] is None


@pytest.mark.slow
def test_longer_waiting_gives_higher_break_loose_friction():
    """The compliant strip (water, exponential contact) waiting 10, 60, 300 and 600 s, then
    sliding 2 mm: the break-loose friction rises strictly with the wait."""
    mu = [compliant_strip_run(start=wait, duration=2.0).summary["sliding"]
          ["break_loose_friction_coefficient"] for wait in (10.0, 60.0, 300.0, 600.0)]
    assert all(m is not None and m > 0 for m in mu)
    assert all(b > a for a, b in zip(mu, mu[1:])), mu


@pytest.mark.parametrize("name", ["sliding_water", "sliding_glycerol"])
def test_the_protocol_studies_expand_to_their_cases_with_the_friction_columns(name):
    """Block1 and Block4, rigid and compliant, waiting 10, 60, 300 and 600 s, each sliding
    55 mm after its wait; the four friction columns (nothing runs)."""
    study = load_study(STUDIES / f"{name}.toml")
    assert len(study.cases) == 16
    columns = [m.column for m in study.metrics]
    assert columns == ["break_loose_friction", "initial_friction_slope_per_m",
                       "steady_friction", "distance_to_steady_friction_m"]
    for case in study.cases:
        sc = case.scene
        assert sc.sliding.start in (10.0, 60.0, 300.0, 600.0)
        assert sc.time.end - sc.sliding.start == pytest.approx(55.0)
        assert math.isclose(sc.sliding.velocity, 1e-3)


@pytest.mark.parametrize("name", ["sliding_glycerol_tilt", "sliding_mud_tilt"])
def test_the_free_tilt_studies_pair_every_free_case_with_its_held_twin(name):
    """Block1 and Block4, compliant, each wait once held and once free; a free case differs
    from its held twin in block.tilt only, so the README's free-against-held rows compare
    like with like (nothing runs)."""
    study = load_study(STUDIES / f"{name}.toml")
    assert len(study.cases) == 16
    held = {}
    free = {}
    for case in study.cases:
        sc = case.scene
        assert sc.effects.block == "compliant"
        assert sc.time.end - sc.sliding.start == pytest.approx(55.0)
        key = (sc.geometry.count, sc.sliding.start)
        (free if sc.block.tilt == "free" else held)[key] = case.raw
    assert set(held) == set(free) == {(c, w) for c in (1, 4) for w in (10.0, 60.0, 300.0, 600.0)}
    for key, raw in free.items():
        twin = dict(held[key], block=dict(held[key].get("block", {}), tilt="free"))
        assert raw == twin, key


@pytest.mark.parametrize("name, fitted", [("sliding_mud_fitted", "sliding_mud"),
                                          ("sliding_grease_fitted", "sliding_grease")])
def test_a_fitted_study_changes_only_the_fitted_yield_stress(name, fitted):
    """The fitted variant runs the literature study's 16 cases with one parameter changed,
    the yield stress (studies/README.md, "Fitting one parameter per fluid")."""
    fit = load_study(STUDIES / f"{name}.toml")
    lit = load_study(STUDIES / f"{fitted}.toml")
    assert len(fit.cases) == len(lit.cases) == 16
    for a, b in zip(fit.cases, lit.cases):
        fa, fb = a.scene.fluid, b.scene.fluid
        assert fa.yield_stress != fb.yield_stress
        assert (fa.model, fa.consistency, fa.flow_index) == (fb.model, fb.consistency,
                                                              fb.flow_index)
        assert a.values == b.values


@pytest.mark.slow
def test_a_sliding_study_writes_the_friction_columns_and_plot(tmp_path):
    """Two rigid Block1 cases on the tile in glycerol (the reduced method, seconds each):
    results.csv holds the friction columns as their runs' summary.json has them, the longer
    wait the higher break-loose friction, and the report draws friction.png."""
    import csv
    import json

    from treadsim.study import run_study

    study_file = tmp_path / "s.toml"
    study_file.write_text(f'''
base = "{STUDIES / 'scenes' / 'protocol_block1.toml'}"
combine = "zip"
metrics = ["break_loose_friction", "initial_friction_slope", "steady_friction",
           "distance_to_steady_friction"]
[[sweep]]
key = "sliding.start"
values = [10.0, 60.0]
[[sweep]]
key = "time.end"
values = [20.0, 70.0]
''')
    out = tmp_path / "out"
    run_study(load_study(study_file), out, resume=False)
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
        header = next(csv.reader(open(out / "results.csv")))
    assert [r["status"] for r in rows] == ["done", "done"]
    at = header.index("distance_to_steady_friction_m")
    assert header[at + 1] == "steady_reached"  # issue 23 item 14: beside the distance
    for r in rows:
        sliding = json.loads((out / "cases" / r["case_id"] / "summary.json").read_text())["sliding"]
        assert float(r["break_loose_friction"]) == sliding["break_loose_friction_coefficient"]
        assert float(r["initial_friction_slope_per_m"]) == sliding["initial_friction_slope_per_m"]
        assert float(r["steady_friction"]) == sliding["steady"]["friction_coefficient"]
        assert r["steady_reached"] == json.dumps(sliding["steady_reached"])
        distance = sliding["distance_to_steady_friction_m"]
        assert (distance is None) == (not sliding["steady_reached"])
        assert r["distance_to_steady_friction_m"] == ("" if distance is None else repr(distance))
    assert float(rows[1]["break_loose_friction"]) > float(rows[0]["break_loose_friction"])
    assert (out / "friction.png").stat().st_size > 0


def test_the_convergence_ladder_of_the_compliant_protocol_block_has_no_reduced_rung():
    """The compliant layer has the full method only: its ladder (studies/README.md,
    "Accuracy and cost") refines the mesh and the time step, with no reduced rung."""
    from treadsim.convergence import _ladder
    from treadsim.scene import load_scene

    scene = STUDIES / "scenes" / "protocol_block1.toml"
    compliant = _ladder(load_scene(scene, ["effects.block=compliant"]))
    assert "numerics.method" not in compliant and "numerics.mesh_size" in compliant
    assert "numerics.method" in _ladder(load_scene(scene))
