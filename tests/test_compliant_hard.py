"""The compliant block's hard cases (issue 5): each a real solve through ``treadsim.run.run_scene``.

Every case must finish with SNES converged at every accepted step (a step is accepted only
then), no NaN, ``u > 0`` everywhere, the volume balance closed to 1e-6 relative and a bounded
step count. ``CASE_FACTS`` collects steps, wall time, balance and min u for the note
(printed with ``pytest -s``).
"""

import csv
import math
import time

import numpy as np
import pytest

from compliant_cases import P0, channel_pad, compliant_scene

from treadsim.fem import MPI  # noqa: F401 - import order (treadsim.fem)

MAX_STEPS = 900
CASE_FACTS = {}


def read_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def check_run(name, sc, outdir, pad=None, max_steps=MAX_STEPS):
    """Run the compliant scene and assert the suite's bar; returns (summary, rows)."""
    from treadsim.fem import MPI
    from treadsim.run import run_scene

    wall = time.perf_counter()
    summary = run_scene(sc, outdir, MPI.COMM_WORLD, [], pad=pad).summary
    wall = time.perf_counter() - wall
    rows = read_rows(outdir / "timeseries.csv")
    assert summary["status"] == "completed"
    assert float(rows[-1]["time_s"]) == pytest.approx(sc.time.end, rel=1e-12)
    for col in ("separation_m", "min_separation_m", "max_separation_m", "fluid_pressure_pa",
                "contact_pressure_pa", "fluid_volume_m3", "drain_outflow_m3"):
        values = np.array([float(r[col]) for r in rows])
        assert np.all(np.isfinite(values)), col
    assert min(float(r["min_separation_m"]) for r in rows) > 0
    balance = max(float(r["volume_balance_error"]) for r in rows)
    assert balance < 1e-6
    assert summary["steps"] <= max_steps
    for f in ("centre_line.png", "separation.png", "contact.png", "summary.json"):
        assert (outdir / f).exists()
    CASE_FACTS[name] = {"steps": summary["steps"], "rejected": summary["rejected_steps"],
                        "wall_s": round(wall, 1), "max_balance": balance,
                        "min_u_m": summary["compliant"]["min_separation_m"],
                        "final_u_m": summary["final"]["separation_m"]}
    print(name, CASE_FACTS[name])
    return summary, rows


@pytest.mark.parametrize("eta", [1e-3, 1e3], ids=["water", "grease"])
@pytest.mark.slow
def test_water_and_grease_from_1mm_with_a_10nm_contact_law(eta, tmp_path):
    """1 mm film, u0 = 10 nm exponential contact, 1e-9 s to 1e10 s: the edges seal first
    (the trapped pocket), the film ends at the contact law's equilibrium."""
    sc = compliant_scene(fluid={"viscosity": eta})
    summary, rows = check_run(f"eta={eta:g}", sc, tmp_path)
    first, last = rows[1], rows[-1]
    assert float(first["max_separation_m"]) > 0.5e-3
    # the pocket: early the centre is far above the sealed edges, late it is gone
    pocket = [float(r["max_separation_m"]) / float(r["min_separation_m"]) for r in rows]
    assert max(pocket) > 100
    if eta == 1e-3:
        assert pocket[-1] < 1.01
        assert float(last["contact_load_share"]) == pytest.approx(1.0, rel=1e-3)


@pytest.mark.slow
def test_initial_film_ending_near_1um(tmp_path):
    """Glycerol from 1 mm to about 1 um: a 0.2 um contact law, equilibrium 0.61 um."""
    sc = compliant_scene(fluid={"viscosity": 1.4}, time={"start": 1e-9, "end": 1e10},
                         surface={"model": "exponential", "beta": 0.5, "u0": "0.2 um"})
    summary, rows = check_run("1mm->1um", sc, tmp_path)
    assert 0.3e-6 < summary["final"]["separation_m"] < 3e-6


@pytest.mark.slow
def test_rough_surface_near_percolation(tmp_path):
    """Persson contact and Bruggeman flow factor at 2 MPa: A/A0 approaches the percolation
    threshold 0.42, phi_p -> 0 traps the fluid (the film stops draining), no failure."""
    from treadsim.problem import resolve

    sc = compliant_scene(surface={"model": "self-affine", "hurst": 0.8, "rms_height": "5.5 um",
                                  "rolloff_wavenumber": "1e4 1/m", "rms_slope": 0.37},
                         load={"nominal_pressure": 2e6, "initial_separation": "100 um"},
                         fluid={"viscosity": 1.4})
    closures = resolve(sc).closures
    assert (closures.contact_choice, closures.flow_factor_choice) == ("persson", "bruggeman")
    summary, rows = check_run("rough near percolation", sc, tmp_path)
    area = float(rows[-1]["contact_area_ratio"])
    assert 0.3 < area < 0.45
    u_centre = float(rows[-1]["centre_separation_m"])
    assert closures.flow_factor(np.array([u_centre]))[0] < 0.05
    assert float(rows[-1]["fluid_pressure_pa"]) > 0.3 * 2e6  # fluid still trapped


@pytest.mark.slow
def test_resolved_channel_1000_times_narrower(tmp_path):
    """Two 12.5 mm blocks and a 25 um wide, 1 mm deep resolved channel (1000x narrower than
    the pad), water, 10 nm contact law, 1e-9 s to 1e10 s."""
    pad = channel_pad(12.5e-3, 25e-6, 1e-3, 10e-3, 12, 6)
    sc = compliant_scene(geometry={"kind": "rectangle", "length": 0.025025, "width": 0.01,
                                   "drained_sides": ["x-", "x+", "y-", "y+"]})
    summary, rows = check_run("resolved channel 25 um", sc, tmp_path, pad=pad)
    assert len(summary["effects"]["block"]["numbers"]["blocks"]) == 2


def test_load_below_initial_contact_pressure_opens_the_film(tmp_path):
    """p0 = 0.16 MPa below p_cont(u(0)) = 0.45 MPa at u(0) = 20 nm: fluid is sucked in, the
    film opens to the contact law's equilibrium (about 30 nm) without failure."""
    sc = compliant_scene(load={"nominal_pressure": P0, "initial_separation": "20 nm"},
                         time={"start": 1e-9, "end": 1e6})
    summary, rows = check_run("film opens", sc, tmp_path)
    u = [float(r["separation_m"]) for r in rows]
    assert u[-1] > u[0]
    u_eq = 10e-9 * math.log(0.5 * 5e6 / 0.75 / P0)
    assert u[-1] == pytest.approx(u_eq, rel=1e-3)
    assert float(rows[-1]["drain_outflow_m3"]) < 0  # inflow
