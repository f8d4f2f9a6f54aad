"""`treadsim surface`: files written for a valid scene, one-line error and no folder otherwise."""

import csv
import json

import pytest

from conftest import SCENES, run_cli

BASE = """[geometry]
kind = "disc"
radius = "10 mm"
[surface]
"""


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TREADSIM_CACHE", str(tmp_path / "cache"))


@pytest.mark.slow
def test_surface_writes_tables_plots_and_summary(tmp_path):
    out = tmp_path / "out"
    r = run_cli("surface", SCENES / "block1.toml", "-o", out)
    assert r.returncode == 0, r.stderr
    for name in ("spectrum.csv", "closures.csv", "summary.json", "spectrum.png",
                 "area_vs_pressure.png", "contact_pressure.png", "area_vs_separation.png",
                 "flow_factor.png"):
        assert (out / name).is_file(), name
    with open(out / "closures.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["separation_m", "contact_pressure_pa", "contact_area_ratio",
                             "flow_factor"]
    with open(out / "spectrum.csv") as f:
        assert next(csv.reader(f)) == ["q_per_m", "C_m4"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rms_height_m"] == pytest.approx(5.5e-6)
    assert summary["rms_slope"] == pytest.approx(0.37)
    for key in ("beta", "u0_m", "beta_computed", "u0_computed_m", "beta_fitted", "u0_fitted_m"):
        assert summary[key] > 0


@pytest.mark.slow
def test_exponential_surface_has_pressure_but_no_area(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(BASE + 'model = "exponential"\nbeta = 0.4\nu0 = "2 um"\n')
    r = run_cli("surface", scene, "-o", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["beta"] == 0.4
    assert not (tmp_path / "out" / "spectrum.csv").exists()


@pytest.mark.parametrize("rows, reason", [
    ("1e3,1e-20\n1e4,-1e-22\n1e5,1e-26\n1e6,1e-30\n", "must be > 0"),
    ("1e3,1e-20\n1e5,1e-22\n1e4,1e-26\n1e6,1e-30\n", "strictly increasing"),
    ("1e3,1e-20\n1e4,1e-22\n", "at least 4 points"),
])
def test_invalid_spectrum_exits_2_with_one_line_and_no_folder(tmp_path, rows, reason):
    (tmp_path / "bad.csv").write_text("q,C\n" + rows)
    scene = tmp_path / "s.toml"
    scene.write_text(BASE + 'model = "spectrum"\nfile = "bad.csv"\n')
    out = tmp_path / "out"
    r = run_cli("surface", scene, "-o", out)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and reason in lines[0] and "surface.file" in lines[0]
    assert not out.exists()


def test_hurst_outside_unit_interval_exits_2(tmp_path):
    out = tmp_path / "out"
    r = run_cli("surface", SCENES / "block1.toml", "-o", out, "--set", "surface.hurst=1.2")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "surface.hurst" in r.stderr and not out.exists()


@pytest.mark.slow
def test_spectrum_file_gives_the_closures_of_the_same_self_affine_spectrum(tmp_path):
    from treadsim.physics.roughness import self_affine
    from treadsim.scene import load_scene
    from treadsim.outputs.surface_report import surface_command

    s = self_affine(0.8, 1e4, rms_height=5.5e-6, rms_slope=0.37)
    (tmp_path / "rubber.csv").write_text(
        "q,C\n" + "\n".join(f"{q:.12e},{c:.12e}" for q, c in zip(s.q, s.C)))
    scene = tmp_path / "s.toml"
    scene.write_text(BASE + 'model = "spectrum"\nfile = "rubber.csv"\n')
    surface_command(load_scene(scene), tmp_path / "out")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["rms_height_m"] == pytest.approx(5.5e-6, rel=1e-6)
    assert summary["u0_m"] == pytest.approx(3.068e-6, rel=2e-3)  # docs/closures.md, self-affine
    assert summary["beta"] == pytest.approx(0.03185, rel=2e-3)
