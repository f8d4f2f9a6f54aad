"""Mass-conserving (JFO / Elrod-Adams) cavitation in the FE film of the rigid block
(docs/sliding.md), against the independent 1D finite-volume solver of
tests/lubrication_1d.py and the closed forms of tests/pad_closed_forms.py.

The pad is the strip of tests/test_sliding.py (25 mm along the sliding direction, drained at
x- and x+ only, its y sides closed: the exact 1D problem), held at a gap. The steady film is
one solve with a log-time step so long (``a0 = 1e-8``) that the storage is negligible.
"""

import functools

import numpy as np
import pytest

import lubrication_1d as l1
import pad_closed_forms as cf
from sliding_cases import (CROWN_GAP, CROWN_RADIUS, ETA, U, W, WIDTH,
                           cavitating_strip_scene as strip_scene)

from treadsim.fem import MPI  # noqa: F401 - import order (treadsim.fem)
from treadsim.geometry import build_pad
from treadsim.problem import resolve
from treadsim.solvers.structures import film_model, film_setting
from treadsim.scene import scene_from_dict

STEADY = 1e-8
"""a0 of the steady solve (per unit log time): storage 1e-8 of the transport."""


def steady(sc, prepare=None):
    """One steady solve of the scene's film: (its sliding row, the film, the Newton
    iterations). ``prepare(pad)`` may edit the pad before the film is built."""
    problem = resolve(sc)
    s = problem.scene
    pad = build_pad(s.geometry, s.numerics, MPI.COMM_WORLD)
    if prepare is not None:
        prepare(pad)
    film = film_model(film_setting(s, problem.closures, problem.effects, pad, []),
                       problem.method, problem.block)
    u = s.load.initial_separation
    result = film.solve(1.5, STEADY, -STEADY * u, u_scale=u, u_guess=u)
    assert result.converged, result
    return film.friction_row(1.5, 0.0, 0.0), film, result.snes_iterations


def rupture(x, theta):
    """The first cavitated position, m."""
    return float(np.min(x[theta < 1 - 1e-9]))


@functools.lru_cache(maxsize=None)
def crown(mesh_size):
    sc = strip_scene({"kind": "crown", "crown_radius": CROWN_RADIUS}, CROWN_GAP, 0.0,
                     mesh_size)
    row, film, its = steady(sc)
    x = film.cavitation.V.tabulate_dof_coordinates()[:, 0]
    return row["normal_force_n"] / WIDTH, rupture(x, film.cavitation.theta.x.array), its, row


@functools.lru_cache(maxsize=None)
def crown_1d(cells=800):
    pad = l1.Pad1D(W, lambda x: (x - W / 2) ** 2 / (2 * CROWN_RADIUS), ETA, U, cells)
    r = pad.mass_conserving(CROWN_GAP, 0.0)
    assert r.converged
    return r


@pytest.mark.slow
def test_crowned_pad_with_zero_cavitation_pressure_matches_the_1d_solver_and_swift_stieber():
    """Load within 1 % at mesh_size 2, converging under refinement; the rupture point within
    a cell of the 1D solver's and of the Swift-Stieber closed form."""
    ref = crown_1d()
    x_r, load = cf.crown_swift_stieber(ETA, U, CROWN_RADIUS, CROWN_GAP, inlet_distance=W / 2)
    assert ref.load == pytest.approx(load, rel=1e-4)  # the two references agree
    ref_rupture = rupture(ref.x, ref.theta) - W / 2
    errors = []
    for ms in (2.0, 1.0):
        fe_load, fe_rupture, its, row = crown(ms)
        errors.append(abs(fe_load / ref.load - 1))
        assert abs(fe_rupture - W / 2 - ref_rupture) <= ms * 1e-3
        assert abs(fe_rupture - W / 2 - x_r) <= ms * 1e-3
        assert row["min_fluid_pressure_pa"] >= -1e-9 * row["max_fluid_pressure_pa"]
        cavitated = np.mean(ref.cavity())
        assert row["cavitated_area_ratio"] == pytest.approx(cavitated, abs=ms * 1e-3 / W)
        print(f"crown mesh_size {ms}: load {fe_load:.2f} N/m (1D {ref.load:.2f}), rupture "
              f"{(fe_rupture - W / 2) * 1e3:.4f} mm (1D {ref_rupture * 1e3:.4f}), "
              f"{its} Newton iterations")
    assert errors[0] < 1e-2
    assert errors[1] < errors[0] / 2


@pytest.mark.parametrize("p_cav", [0.0, -97e3])
def test_reversed_tilted_pad_suction_is_bounded_by_the_cavitation_pressure(p_cav):
    """Full film, the reversed pad (xi = 1/11) sucks -0.44 MPa; with cavitation p >= p_cav,
    p = 0 nothing below ambient at p_cav = 0, and the load lies above the full film's."""
    shape, u = {"kind": "tilt", "rise": -30e-6}, 3e-6
    full, _, _ = steady(strip_scene(shape, u, p_cav, 2.0, cavitation="none"))
    row, film, its = steady(strip_scene(shape, u, p_cav, 2.0))
    assert full["min_fluid_pressure_pa"] < min(-3e5, 3 * p_cav)
    low = row["min_fluid_pressure_pa"]
    assert low >= p_cav - 1e-9 * abs(full["min_fluid_pressure_pa"])
    assert low == pytest.approx(p_cav, abs=1e-9 * abs(full["min_fluid_pressure_pa"]))
    assert row["normal_force_n"] > full["normal_force_n"]
    assert row["cavitated_area_ratio"] > 0.5
    ref = l1.Pad1D(W, lambda x: 30e-6 * x / W, ETA, U, 800).mass_conserving(u, p_cav)
    assert ref.converged
    print(f"reversed tilt p_cav {p_cav:g}: load {row['normal_force_n'] / WIDTH:.3f} N/m (1D "
          f"{ref.load:.3f}), {its} Newton iterations")
    assert row["normal_force_n"] / WIDTH == pytest.approx(ref.load, rel=2e-2, abs=1e-3 * abs(
        full["normal_force_n"] / WIDTH))


POCKET = dict(u=10e-6, rise=0.1e-6, start=0.005, end=0.010, depth=10e-6)
"""A 10 um pocket on [5, 10] mm of a pad converging by 0.1 um (tests/test_lubrication_1d.py)."""


def cut_pocket(pad):
    """The pocket as a channel depth on the cells within [start, end] (their edges follow the
    mesh: within a cell of the pocket's)."""
    from treadsim.fem import dolfinx

    mesh, tdim = pad.mesh, pad.mesh.topology.dim
    x = mesh.geometry.x[mesh.geometry.dofmaps[0], 0]
    inside = (x.min(axis=1) >= POCKET["start"] - 1e-12) & (x.max(axis=1) <= POCKET["end"] + 1e-12)
    tag = max(pad.depth, default=0) + 100
    cells, values = pad.cell_tags.indices, pad.cell_tags.values.copy()
    values[inside[cells]] = tag
    pad.cell_tags = dolfinx.mesh.meshtags(mesh, tdim, cells, values)
    pad.depth = dict(pad.depth) | {tag: POCKET["depth"]}


def test_pocket_mass_conserving_load_and_cavity_match_the_1d_solver():
    """Several times below half-Sommerfeld; the load within 1 % at mesh_size 2 and closer at
    1, the cavity's ends within a cell of the 1D solver's."""
    u, rise, a, b, d = (POCKET[k] for k in ("u", "rise", "start", "end", "depth"))
    shape = lambda x: rise * (1 - x / W) + np.where((x >= a) & (x < b), d, 0.0)  # noqa: E731
    pad = l1.Pad1D(W, shape, ETA, U, 1000, breaks=[a, b])
    ref = pad.mass_conserving(u, 0.0)
    assert ref.converged
    half = pad.half_sommerfeld(u, 0.0).load
    ref_cav = ref.x[ref.cavity()]
    errors = []
    for ms in (2.0, 1.0):
        sc = strip_scene({"kind": "tilt", "rise": rise}, u, 0.0, ms)
        row, film, its = steady(sc, cut_pocket)
        load = row["normal_force_n"] / WIDTH
        x = film.cavitation.V.tabulate_dof_coordinates()[:, 0]
        cavity = x[film.cavitation.theta.x.array < 1 - 1e-9]
        errors.append(abs(load / ref.load - 1))
        assert half > 5 * load > 0
        assert abs(cavity.min() - ref_cav.min()) <= ms * 1e-3
        assert abs(cavity.max() - ref_cav.max()) <= ms * 1e-3
        print(f"pocket mesh_size {ms}: load {load:.3f} N/m (1D {ref.load:.3f}, half-Sommerfeld"
              f" {half:.1f}), cavity [{cavity.min() * 1e3:.3f}, {cavity.max() * 1e3:.3f}] mm "
              f"(1D [{ref_cav.min() * 1e3:.3f}, {ref_cav.max() * 1e3:.3f}]), {its} Newton "
              "iterations")
    assert errors[0] < 1e-2
    assert errors[1] < errors[0]


def test_a_sliding_run_with_cavitation_reaches_the_steady_crown_and_reports_its_newton_steps(
        tmp_path):
    """Gap control through the time loop (theta's BDF history): after 3 L slid the film is the
    steady one, the volume balance closes to 1e-6; the Newton iterations per step are
    reported, not asserted tight."""
    from treadsim.run import run_scene

    sc = strip_scene({"kind": "crown", "crown_radius": CROWN_RADIUS}, CROWN_GAP, 0.0, 2.0,
                     time=(1e-2, 1.0 + 3 * W / U))
    result = run_scene(sc, tmp_path, MPI.COMM_WORLD, [], progress=False)
    s = result.series
    steady_load, _, _, steady_row = crown(2.0)
    after = s["time_s"] > 1.0
    assert s["normal_force_n"][-1] / WIDTH == pytest.approx(steady_load, rel=1e-4)
    assert s["cavitated_area_ratio"][-1] == pytest.approx(
        steady_row["cavitated_area_ratio"], abs=1e-12)
    assert np.all(s["min_fluid_pressure_pa"][after] >= -1e-9 * s["max_fluid_pressure_pa"][-1])
    # the volume balance closes: the film's fluid int theta h plus what left by the drains
    total = s["fluid_volume_m3"] + s["drain_outflow_m3"]
    assert np.max(np.abs(total / total[0] - 1)) < 1e-6
    # the film holds less fluid than its gap once it cavitates
    gap_volume = CROWN_GAP * W * WIDTH + WIDTH * ((W / 2) ** 3 / 3 * 2) / (2 * CROWN_RADIUS)
    assert s["fluid_volume_m3"][-1] < 0.95 * gap_volume
    its = s["snes_iterations"][after]
    assert np.all(its >= 1)
    print(f"crown run: volume balance {np.max(np.abs(total / total[0] - 1)):.1e}, "
          f"{int(after.sum())} sliding steps, Newton iterations per step: mean "
          f"{np.mean(its):.2f}, max {int(np.max(its))}, first {its[:5].tolist()}")


def test_a_cavitating_free_tilt_whose_edge_meets_the_substrate_ends_in_one_line_with_its_volume(
        tmp_path):
    """Block1's 20 um tilted pad, free to tilt about a pivot 5 mm before its centre, on a
    smooth substrate: the plate rocks onto its x- edge within 0.07 s, the steps shrink to
    dt/t = 1e-9 and the run stops with exit code 3 and one line. The stored theta levels
    keep the integrator's own log times at every step size (before, a step below ~1e-7
    raised "theta's BDF weight ... is not the step's" at row 81), so the film's fluid
    ``int theta h`` plus the drains' outflow stays the initial volume to 1e-10."""
    import csv

    from conftest import run_cli

    out = tmp_path / "run"
    r = run_cli("-q", "run", "studies/scenes/block1_tilted_sliding.toml", "-o", out,
                "--set", "numerics.mesh_size=4", "--set", "time.end=40",
                "--set", "time.outputs=[]", "--set", 'block.tilt="free"',
                "--set", 'block.pivot_offset="-5 mm"')
    assert r.returncode == 3, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert "the block reaches the substrate" in r.stderr
    rows = list(csv.DictReader(open(out / "timeseries.csv")))
    total = np.array([float(row["fluid_volume_m3"]) + float(row["drain_outflow_m3"])
                      for row in rows])
    assert np.max(np.abs(total / total[0] - 1)) < 1e-10
    assert max(float(row["cavitated_area_ratio"]) for row in rows) > 0.05
    assert float(rows[-1]["smallest_gap_m"]) < 1e-12
    steps = np.diff(np.log([float(row["time_s"]) for row in rows]))
    assert steps[-1] < 1e-7


def test_the_compliant_layer_under_a_reversed_tilt_cavitates_through_steps_of_1e_7(tmp_path):
    """The compliant layer under Block1's tilted pad reversed (the rise -20 um: a diverging
    film when sliding): it sucks, cavitates over half the pad and takes steps down to
    dt/t ~ 1e-7, where theta's recomputed BDF weights parted from the loop's in the last
    bits (before, "theta's BDF weight 2.28975e+07 is not the step's" ended it). It runs to
    40 s, and int theta h plus the drains' outflow stays the initial volume to 1e-10."""
    import csv

    from conftest import run_cli

    out = tmp_path / "run"
    r = run_cli("-q", "run", "studies/scenes/block1_tilted_sliding.toml", "-o", out,
                "--set", "numerics.mesh_size=4", "--set", "time.end=40",
                "--set", "time.outputs=[]", "--set", 'geometry.shape.rise="-20 um"',
                "--set", 'effects.block="compliant"')
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(out / "timeseries.csv")))
    assert float(rows[-1]["time_s"]) == 40.0
    total = np.array([float(row["fluid_volume_m3"]) + float(row["drain_outflow_m3"])
                      for row in rows])
    assert np.max(np.abs(total / total[0] - 1)) < 1e-10
    assert max(float(row["cavitated_area_ratio"]) for row in rows) > 0.5
    steps = np.diff(np.log([float(row["time_s"]) for row in rows]))
    assert steps.min() < 1e-6
