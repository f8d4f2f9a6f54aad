"""The literate demos of demos/ run as a user runs them, and print what they claim: each
against its closed form (eq. (10), the van der Waals film's h_eq, the force balance)."""

import re

import pytest

from conftest import ROOT, run_python

DEMOS = ROOT / "demos"


def _numbers(pattern: str, text: str) -> list[float]:
    return [float(x) for x in re.findall(pattern, text)]


def test_squeeze_out_demo_meets_eq10():
    out = run_python(str(DEMOS / "squeeze_out.py"))
    assert out.returncode == 0, out.stderr
    differences = _numbers(r"relative difference ([0-9.e+-]+)", out.stdout)
    assert len(differences) == 2 and max(differences) < 1e-2


def test_custom_scene_demo_stops_at_the_van_der_waals_film():
    out = run_python(str(DEMOS / "custom_scene.py"))
    assert out.returncode == 0, out.stderr
    assert "van-der-waals" in out.stdout or "Pi = A_H" in out.stdout
    assert _numbers(r"relative difference ([0-9.e+-]+)", out.stdout)[0] < 1e-3


def test_sliding_protocol_demo_keeps_the_normal_force():
    out = run_python(str(DEMOS / "sliding_protocol.py"))
    assert out.returncode == 0, out.stderr
    assert _numbers(r"worst relative difference ([0-9.e+-]+)", out.stdout)[0] < 1e-9
    mu = _numbers(r"mu = ([0-9.]+)", out.stdout)
    assert len(mu) == 4 and mu == sorted(mu)  # the friction rises as the film drains


@pytest.mark.slow
def test_study_demo_scales_with_the_viscosity():
    out = run_python(str(DEMOS / "study_from_python.py"))
    assert out.returncode == 0, out.stderr
    pairs = re.findall(r": ([0-9.e+-]+) s \(eq\. \(10\): ([0-9.e+-]+) s\)", out.stdout)
    assert len(pairs) == 3
    assert all(abs(float(t) / float(c) - 1) < 1.5e-2 for t, c in pairs)
