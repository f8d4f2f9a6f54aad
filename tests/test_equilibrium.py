"""The equilibrium contact (asperities carry the whole load) and the metrics measured against
it, which do not depend on ``time.end``: checked against eq. (6)'s quadrature and against
Persson's A/A0(p0)."""

import json
import math

import pytest
from scipy.integrate import quad

from conftest import run_cli

STRIP = """
[geometry]
kind = "rectangle"
length = "10 mm"
width = "100 mm"
drained_sides = ["x-", "x+"]

[surface]
model = "exponential"
beta = 0.3
u0 = "2 um"

[rubber]
youngs_modulus = "5 MPa"

[fluid]
viscosity = "1e-3 Pa*s"

[load]
nominal_pressure = "0.16 MPa"
initial_separation = "100 um"

[time]
start = "1e-6 s"
end = "1e4 s"

[effects]
block = "rigid"

[numerics]
time_tolerance = 1e-6
"""


@pytest.mark.slow
def test_strip_reaches_equilibrium_contact_at_the_quadrature_time(tmp_path):
    """Eq. (6) with eq. (8): du/dt = -u^3 (p0 - beta E* e^(-u/u0)) / (4 eta a^2) on the strip
    (a = 5 mm; the 100 mm length adds < 1e-3 of end drainage), so the load share reaches
    0.9 where e^(-u/u0) = 0.9 p0 / (beta E*), at t0 + the integral of dt/du."""
    scene = tmp_path / "strip.toml"
    scene.write_text(STRIP)
    done = run_cli("run", scene, "-o", tmp_path / "out")
    assert done.returncode == 0, done.stderr[-3000:]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    beta, u0, p0, eta, a = 0.3, 2e-6, 0.16e6, 1e-3, 5e-3
    e_star = 5e6 / (1 - 0.5**2)
    u_eq = u0 * math.log(beta * e_star / p0)
    assert s["equilibrium"]["separation_m"] == pytest.approx(u_eq, rel=1e-9)
    assert s["equilibrium"]["contact_load_share"] == 1.0
    u_90 = u0 * math.log(beta * e_star / (0.9 * p0))
    dt_du = lambda u: 4 * eta * a**2 / (u**3 * (p0 - beta * e_star * math.exp(-u / u0)))  # noqa: E731
    t_90 = 1e-6 + quad(dt_du, u_90, 100e-6, limit=200)[0]
    measured = s["milestones"]["contact_fraction_of_equilibrium"]["0.9"]
    # the end drainage of the 100 mm long sides speeds the strip up by about 2 a / L = 1 %
    assert measured == pytest.approx(t_90, rel=1e-2)
    assert measured < t_90

    from treadsim.outputs.records import read_timeseries
    from treadsim.study import _parse_metric, collect_metrics

    series = read_timeseries(tmp_path / "out" / "timeseries.csv", p0)
    metrics = [_parse_metric(m) for m in ("time_to_equilibrium_contact 0.9",
                                          "equilibrium_fraction_at 1e4 s",
                                          "time_to_contact_area 0.5")]
    got = collect_metrics(metrics, s, series)
    assert got["time_to_equilibrium_contact_0.9_s"] == pytest.approx(measured, rel=1e-9)
    assert got["equilibrium_fraction_at_1e4s"] == pytest.approx(1.0, abs=1e-3)
    # the load share (this law has no area) reaches 0.5 where p_cont = p0 / 2
    u_50 = u0 * math.log(beta * e_star / (0.5 * p0))
    t_50 = 1e-6 + quad(dt_du, u_50, 100e-6, limit=200)[0]
    assert got["time_to_contact_area_0.5_s"] == pytest.approx(t_50, rel=1e-2)


def test_equilibrium_area_is_persson_area_at_the_nominal_pressure():
    """A/A0 at u_eq (through u(p) and its inverse) against erf(p0 / (E* sqrt(pi m2)))."""
    from treadsim.physics.contact import contact_area_ratio
    from treadsim.physics.roughness import spectrum_for_surface
    from treadsim.outputs.run_output import equilibrium
    from treadsim.problem import resolve
    from treadsim.scene import scene_from_dict

    import tomllib
    raw = tomllib.loads(STRIP)
    raw["surface"] = {"model": "self-affine", "hurst": 0.8, "rms_height": "5.5 um",
                      "rms_slope": 0.37, "rolloff_wavenumber": "1e4 1/m"}
    raw["effects"]["contact"] = "persson"
    scene = scene_from_dict(raw)
    eq = equilibrium(resolve(scene).closures, 0.16e6)
    expected = float(contact_area_ratio(spectrum_for_surface(scene.surface),
                                        scene.rubber.effective_modulus, 0.16e6))
    assert eq["contact_area_ratio"] == pytest.approx(expected, rel=1e-3)
    assert 0.05 < expected < 0.2
