"""Errors fall at the expected order: P1 <psi> as h^2, BDF2 time error as (steps)^-2."""

import numpy as np

from solver_standin import mean_psi_from_rate, rectangle_pad, run_film, smooth_closures


def test_p1_mean_psi_converges_at_second_order():
    from treadsim.solvers.options import DEFAULTS
    from treadsim.solvers.rigid import RigidFilm

    a, exact = 0.02, 0.0351442 * 0.02**2
    ns = np.array([8, 16, 32])
    errors = []
    for n in ns:
        film = RigidFilm(rectangle_pad(a, a, int(n)), smooth_closures(), 1.4, 1.6e5, 1,
                         DEFAULTS)
        errors.append(abs(mean_psi_from_rate(film, 1e-5) / exact - 1))
    order = np.polyfit(np.log(a / ns), np.log(errors), 1)[0]
    assert abs(order - 2.0) < 0.1, (order, errors)


def test_bdf2_time_error_is_second_order_in_the_step_count():
    """Strip on P2 (exact in space): global error of eq. (10) against the number of steps."""
    w, p0, eta, u0 = 0.01, 1.6e5, 1.4, 1e-4
    pad = rectangle_pad(w, 0.2 * w, 4, drained=("x-", "x+"), ny=1)
    steps, errors = [], []
    for tol in (1e-3, 1e-4, 1e-5):
        _, levels, stats = run_film(pad, smooth_closures(), degree=2, tol=tol, t_end=1e4)
        t = np.array([lv.t for lv in levels])
        u = np.array([lv.u for lv in levels])
        exact = (1 / u0**2 + 2 * t * p0 / (eta * w**2)) ** -0.5
        steps.append(stats.steps)
        errors.append(np.max(np.abs(u / exact - 1)))
    order = -np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert abs(order - 2.0) < 0.3, (order, steps, errors)
    assert errors[-1] < errors[0]
