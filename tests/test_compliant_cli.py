"""``treadsim run`` with ``effects.block = "compliant"``: the output folder, and the failure
policy (one line naming the time, the residual and what to try; all output so far on disk)."""

import csv
import json

import pytest

from conftest import run_cli

SCENE = """
[geometry]
kind = "rectangle"
length = "25 mm"
width = "10 mm"
drained_sides = ["x-", "x+"]
[surface]
{surface}
[fluid]
viscosity = 1e-3
[load]
nominal_pressure = "0.16 MPa"
initial_separation = "1 mm"
[time]
start = 1e-9
end = 1e4
outputs = ["1 s"]
milestones = ["1 um"]
[effects]
block = "compliant"
[numerics]
time_tolerance = 1e-3
"""


@pytest.mark.slow
def test_run_writes_the_compliant_outputs(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE.format(surface='model = "exponential"\nbeta = 0.5\nu0 = "10 nm"'))
    proc = run_cli("run", scene, "-o", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = tmp_path / "out"
    for name in ("timeseries.csv", "summary.json", "separation.png", "contact.png",
                 "centre_line.png"):
        assert (out / name).exists(), name
    assert (out / "fields.bp").exists() or (out / "fields.xdmf").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["effects"]["block"]["choice"] == "compliant"
    assert summary["compliant"]["max_volume_balance_error"] < 1e-6
    assert summary["milestones"]["separation"]["1e-06"] > 0


@pytest.mark.slow
def test_smooth_soft_layer_seals_its_edges_on_the_wall(tmp_path):
    """A smooth pair has no contact law: the soft layer's edges close (u -> 0 at p = 0) onto
    the solver's wall (u_wall = 1 nm) instead of failing; the pocket stays trapped."""
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE.format(surface='model = "smooth"'))
    proc = run_cli("run", scene, "-o", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["compliant"]["wall_separation_m"] == 1e-9
    assert 0.9e-9 < summary["compliant"]["min_separation_m"] < 3e-9
    with open(tmp_path / "out" / "timeseries.csv") as f:
        last = list(csv.DictReader(f))[-1]
    assert float(last["max_separation_m"]) > 100 * float(last["min_separation_m"])


def test_a_step_that_cannot_be_taken_is_one_line_with_the_output_on_disk(tmp_path, monkeypatch):
    """From the 40th solve on, every solve fails: the step is cut to the smallest step, then the
    run stops with one line (time, min u, residual, SNES reason, what to try) and everything
    up to it is written (timeseries.csv, summary.json with status failed, plots)."""
    from compliant_cases import compliant_scene

    from treadsim.solvers import compliant
    from treadsim.fem import MPI
    from treadsim.run import run_scene
    from treadsim.solvers.integrate import StepFailure

    real = compliant.CompliantFilm.solve
    calls = {"n": 0}

    def failing(self, *args, **kwargs):
        calls["n"] += 1
        res = real(self, *args, **kwargs)
        if calls["n"] >= 40:
            res.converged, res.reason = False, -5
        return res

    monkeypatch.setattr(compliant.CompliantFilm, "solve", failing)
    sc = compliant_scene(time={"start": 1e-9, "end": 1e4})
    try:
        run_scene(sc, tmp_path, MPI.COMM_WORLD, [])
    except StepFailure as e:
        message = str(e)
    else:
        raise AssertionError("the run did not fail")
    assert "\n" not in message
    assert message.startswith("no time step possible at t = ")
    assert "SNES reason -5" in message and "try" in message
    with open(tmp_path / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) >= 30
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["failure"] == message
    assert (tmp_path / "centre_line.png").exists() and (tmp_path / "separation.png").exists()


@pytest.mark.slow
def test_minimal_outputs_write_the_table_and_the_summary_only(tmp_path):
    """``--outputs minimal`` (issue 23, item 19): a sliding compliant run writes
    timeseries.csv and summary.json, no plot and no snapshot, and its numbers are the full
    run's."""
    from conftest import SCENES

    sets = ["--set", "numerics.mesh_size=4", "--set", 'effects.block="compliant"', "--set",
            'time.end="13 s"', "--set", 'time.outputs=["12 s"]']
    full = run_cli("run", SCENES / "protocol_block4.toml", *sets, "-o", tmp_path / "full")
    small = run_cli("run", SCENES / "protocol_block4.toml", *sets, "--outputs", "minimal",
                    "-o", tmp_path / "small")
    assert full.returncode == 0 and small.returncode == 0, small.stderr
    assert {"friction.png", "fields.bp", "centre_line.png"} <= \
        {p.name for p in (tmp_path / "full").iterdir()}
    assert sorted(p.name for p in (tmp_path / "small").iterdir()) == ["summary.json",
                                                                      "timeseries.csv"]
    assert (tmp_path / "small" / "timeseries.csv").read_text() == \
        (tmp_path / "full" / "timeseries.csv").read_text()
    resumed = run_cli("run", "--resume", tmp_path / "small", "--outputs", "minimal")
    assert resumed.returncode == 2 and "--outputs" in resumed.stderr
