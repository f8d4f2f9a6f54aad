"""``treadsim run`` with ``effects.block = "compliant"``: the output folder, and the failure
policy (one line naming the time, the residual and what to try; all output so far on disk)."""

import csv
import json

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


def test_edges_closing_on_a_smooth_surface_fail_with_one_line(tmp_path):
    """A smooth pair has no contact law: the soft layer's edges close (u -> 0 at p = 0) and no
    step is possible. One line, the time and what to try; the steps so far are written."""
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE.format(surface='model = "smooth"'))
    proc = run_cli("run", scene, "-o", tmp_path / "out")
    assert proc.returncode != 0
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr[-2000:]
    assert "no time step possible at t =" in lines[0]
    assert "contact law" in lines[0]
    with open(tmp_path / "out" / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) > 10
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "failed"
