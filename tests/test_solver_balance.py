"""Fluid volume balance: volume lost = time-integrated consistent drain outflow."""

import numpy as np

from solver_standin import exponential_closures, rectangle_pad, run_film


def test_volume_lost_equals_drain_outflow():
    pad = rectangle_pad(10e-3, 20e-3, 8, drained=("x-", "x+", "y-"))
    film, levels, _ = run_film(pad, exponential_closures(0.3, 2e-6, 6.7e6), t_end=1e4)
    v0 = film.fluid_volume(levels[0].u)
    lost = np.array([v0 - film.fluid_volume(lv.u) for lv in levels[1:]])
    out = np.array([lv.outflow for lv in levels[1:]])
    assert levels[-1].u < 0.2 * levels[0].u  # most of the film is gone
    assert np.max(np.abs(out / lost - 1)) < 1e-6
    rates = np.array([lv.outflow_rate for lv in levels[1:]])
    assert np.all(rates > -1e-4 * rates.max())  # fluid leaves (BDF2 may overshoot the
    #                                             rest state by less than the tolerance)
