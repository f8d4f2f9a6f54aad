"""Errors fall at the expected order: P1 <psi> as h^2, BDF2 time error as (steps)^-2."""

import numpy as np
import pytest

from solver_cases import ETA, P0, U0, film_for, mean_psi_from_rate, run_film, scene


@pytest.mark.slow
def test_p1_mean_psi_converges_at_second_order():
    a, exact = 0.02, 0.0351442 * 0.02**2
    sizes = np.array([1.0, 0.5, 0.25])  # numerics.mesh_size: h is proportional to it
    errors = []
    for ms in sizes:
        film = film_for(scene({"kind": "rectangle", "length": a, "width": a}, mesh_size=ms))
        errors.append(abs(mean_psi_from_rate(film, 1e-5) / exact - 1))
    order = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert abs(order - 2.0) < 0.2, (order, errors)


@pytest.mark.slow
def test_bdf2_time_error_is_second_order_in_the_step_count():
    """Strip on P2 (exact in space): global error of eq. (10) against the number of steps."""
    w = 0.01
    geometry = {"kind": "rectangle", "length": w, "width": 0.2 * w,
                "drained_sides": ["x-", "x+"]}
    steps, errors = [], []
    for tol in (1e-3, 1e-4, 1e-5):
        _, levels, stats = run_film(scene(geometry, degree=2, tol=tol, mesh_size=2.0))
        t = np.array([lv.t for lv in levels])
        u = np.array([lv.u for lv in levels])
        exact = (1 / U0**2 + 2 * t * P0 / (ETA * w**2)) ** -0.5
        steps.append(stats.steps)
        errors.append(np.max(np.abs(u / exact - 1)))
    order = -np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert abs(order - 2.0) < 0.3, (order, steps, errors)
