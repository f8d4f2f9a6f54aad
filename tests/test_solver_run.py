"""`treadsim run` as a user runs it: the output contract, MPI reproducibility, failure policy."""

import csv
import json

import numpy as np
import pytest

from conftest import run_cli

SCENE = """
[geometry]
kind = "rectangle"
length = "10 mm"
width = "20 mm"
drained_sides = ["x-", "x+", "y-"]

[surface]
model = "exponential"
beta = 0.3
u0 = "2 um"

[fluid]
viscosity = "1.4 Pa*s"

[load]
nominal_pressure = "0.16 MPa"
initial_separation = "100 um"

[time]
end = "1e4 s"
milestones = ["10 um"]
outputs = ["1 s", "10 s"]

[effects]
block = "rigid"

[numerics]
mesh_size = 2.0
method = "full"
"""


def _table(folder):
    with open(folder / "timeseries.csv") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scene") / "pad.toml"
    path.write_text(SCENE)
    return path


@pytest.fixture(scope="module")
def serial(scene_file):
    out = scene_file.parent / "serial"
    done = run_cli("run", scene_file, "-o", out)
    assert done.returncode == 0, done.stderr[-3000:]
    return out


@pytest.mark.slow
def test_run_writes_the_design_outputs(serial):
    rows = _table(serial)
    for column in ("time_s", "separation_m", "contact_area_ratio", "fluid_pressure_pa",
                   "contact_pressure_pa", "fluid_volume_m3", "drain_outflow_m3"):
        assert column in rows[0]
    t = [float(r["time_s"]) for r in rows]
    assert t[0] == 1e-6 and t[-1] == 1e4 and 1.0 in t and 10.0 in t  # exact hits
    s = json.loads((serial / "summary.json").read_text())
    assert s["status"] == "completed" and s["mpi_ranks"] == 1
    assert s["scene"]["geometry"]["kind"] == "rectangle"
    assert {"contact", "flow_factor", "block"} <= set(s["effects"])
    assert s["effects"]["method"]["choice"] == "full" and s["effects"]["block"]["choice"] == "rigid"
    assert s["effects"]["contact"]["choice"] == "exponential"
    assert s["milestones"]["separation"]["1e-05"] > 0
    assert 0 < s["milestones"]["contact_fraction_of_final"]["0.5"] < \
        s["milestones"]["contact_fraction_of_final"]["0.9"]
    assert s["final"]["separation_m"] == pytest.approx(float(rows[-1]["separation_m"]))
    assert s["steps"] == len(rows) - 1 and s["dofs"] > 0
    assert {"setup", "solve"} <= set(s["wall_time_s"]) and "dolfinx" in s["versions"]
    assert (serial / "separation.png").is_file() and (serial / "contact.png").is_file()
    assert (serial / "pressure.bp").exists() or (serial / "pressure.xdmf").exists()


@pytest.mark.slow
def test_full_transient_agrees_with_the_reduced_method(scene_file, serial):
    """Second method: the resistance table + ODE (``numerics.method = reduced``)."""
    out = scene_file.parent / "reduced"
    done = run_cli("run", scene_file, "-o", out, "--set", "numerics.method='reduced'",
                   "--set", "numerics.time_tolerance=1e-6")
    assert done.returncode == 0, done.stderr[-3000:]
    full = json.loads((serial / "summary.json").read_text())["milestones"]
    reduced = json.loads((out / "summary.json").read_text())["milestones"]
    assert reduced["separation"]["1e-05"] == pytest.approx(full["separation"]["1e-05"],
                                                           rel=3e-3)
    for f in ("0.5", "0.9"):
        assert reduced["contact_fraction_of_final"][f] == pytest.approx(
            full["contact_fraction_of_final"][f], rel=3e-3)


@pytest.mark.mpi
def test_two_ranks_reproduce_the_serial_timeseries(scene_file, serial):
    out = scene_file.parent / "two"
    done = run_cli("run", scene_file, "-o", out, ranks=2)
    assert done.returncode == 0, done.stderr[-3000:]
    a, b = _table(serial), _table(out)
    assert len(a) == len(b)  # the same step sequence
    for col in ("time_s", "separation_m", "contact_pressure_pa", "fluid_volume_m3"):
        np.testing.assert_allclose([float(r[col]) for r in b], [float(r[col]) for r in a],
                                   rtol=1e-8, err_msg=col)
    np.testing.assert_allclose([float(r["drain_outflow_m3"]) for r in b[1:]],
                               [float(r["drain_outflow_m3"]) for r in a[1:]], rtol=1e-8)
    p = [float(r["fluid_pressure_pa"]) for r in a]
    np.testing.assert_allclose([float(r["fluid_pressure_pa"]) for r in b], p, rtol=1e-8,
                               atol=1e-8 * max(p))
    assert json.loads((out / "summary.json").read_text())["mpi_ranks"] == 2


def test_a_step_that_cannot_be_taken_stops_with_one_line(scene_file):
    out = scene_file.parent / "failed"
    done = run_cli("run", scene_file, "-o", out, "--", "-snes_max_it", "0")
    assert done.returncode == 3  # a solver failure (2 is bad input)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "no time step possible at t = 1e-06 s" in lines[0], done.stderr
    assert len(_table(out)) == 1  # the initial state is on disk
    assert json.loads((out / "summary.json").read_text())["status"] == "failed"
