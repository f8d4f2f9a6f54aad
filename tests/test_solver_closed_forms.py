"""The rigid solver against the closed forms of docs/design.md s. 2 (smooth surfaces)."""

import math

import numpy as np
import pytest

from solver_cases import ETA, P0, U0, film_for, mean_psi_from_rate, run_film, scene


def rectangle_mean_psi(a, b, terms=401):
    """Mean over an a x b rectangle of psi (-Lap psi = 1, psi = 0 on the edges), m^2,
    from the double sine series sum_{m,n odd} 64 / (pi^6 m^2 n^2 (m^2/a^2 + n^2/b^2))."""
    k = np.arange(1, terms + 1, 2, dtype=float)
    m, n = np.meshgrid(k, k, indexing="ij")
    return float(np.sum(64.0 / (math.pi**6 * m**2 * n**2 * (m**2 / a**2 + n**2 / b**2))))


@pytest.mark.slow
def test_strip_follows_eq10():
    """Strip of width w drained on its long edges: 1/u^2 - 1/u0^2 = 2 t p0 / (eta w^2)."""
    w = 0.01
    sc = scene({"kind": "rectangle", "length": w, "width": 0.2 * w,
                "drained_sides": ["x-", "x+"]}, degree=2, tol=1e-5, end=1e6)
    _, levels, _ = run_film(sc)
    t = np.array([lv.t for lv in levels])
    u = np.array([lv.u for lv in levels])
    exact = (1 / U0**2 + 2 * t * P0 / (ETA * w**2)) ** -0.5
    assert u[-1] < 1e-3 * U0  # the run spans the whole squeeze-out
    assert np.max(np.abs(u / exact - 1)) < 1e-3


@pytest.mark.slow
def test_disc_follows_stefan():
    """Disc of radius R: du/dt = -2 u^3 p0 / (3 eta R^2), integrated in closed form."""
    R = 5e-3
    sc = scene({"kind": "disc", "radius": R}, degree=2, tol=1e-5, mesh_size=0.5)
    _, levels, _ = run_film(sc)
    t = np.array([lv.t for lv in levels])
    u = np.array([lv.u for lv in levels])
    exact = (1 / U0**2 + 4 * P0 * t / (3 * ETA * R**2)) ** -0.5
    assert np.max(np.abs(u / exact - 1)) < 3e-3  # polygonal rim: area off by ~(h/R)^2


def test_square_mean_psi():
    """Square of side a: <psi> = 0.0351442 a^2, read from the solve's squeeze rate."""
    a = 0.02
    film = film_for(scene({"kind": "rectangle", "length": a, "width": a}, degree=2,
                          mesh_size=0.5))
    assert mean_psi_from_rate(film, 1e-5) / a**2 == pytest.approx(0.0351442, rel=2e-5)
    assert rectangle_mean_psi(1.0, 1.0) == pytest.approx(0.0351442, rel=3e-6)


@pytest.mark.slow
def test_block4_against_block1():
    """Smooth Block4 against Block1, all sides draining: the ratio of the times to the same
    separation is the ratio of the blocks' <psi> from the double sine series."""
    from treadsim.outputs.run_output import crossing_time

    block1 = {"kind": "rectangle", "length": 25e-3, "width": 50e-3}
    block4 = {"kind": "blocks", "count": 4, "length": 6.25e-3, "width": 50e-3, "gap": 2e-3}
    times = []
    for g in (block1, block4):
        _, levels, _ = run_film(scene(g, degree=2, tol=1e-5, end=1e5, mesh_size=2.0))
        t = [lv.t for lv in levels]
        times.append(crossing_time(t, [math.log(lv.u) for lv in levels], math.log(1e-6)))
    series = rectangle_mean_psi(25e-3, 50e-3) / rectangle_mean_psi(6.25e-3, 50e-3)
    assert series == pytest.approx(11.9, abs=0.05)  # the number for the paper's blocks
    assert times[0] / times[1] == pytest.approx(series, rel=2e-3)
