"""Fluid volume balance: volume lost = time-integrated consistent drain outflow."""

import numpy as np

from solver_cases import run_film, scene


def test_volume_lost_equals_drain_outflow():
    sc = scene({"kind": "rectangle", "length": 10e-3, "width": 20e-3,
                "drained_sides": ["x-", "x+", "y-"]},
               surface={"model": "exponential", "beta": 0.3, "u0": 2e-6})
    film, levels, _ = run_film(sc)
    v0 = film.fluid_volume(levels[0].u)
    lost = np.array([v0 - film.fluid_volume(lv.u) for lv in levels[1:]])
    out = np.array([lv.outflow for lv in levels[1:]])
    assert levels[-1].u < 0.2 * levels[0].u  # most of the film is gone
    assert np.max(np.abs(out / lost - 1)) < 1e-6
    rates = np.array([lv.outflow_rate for lv in levels[1:]])
    assert np.all(rates > -1e-4 * rates.max())  # fluid leaves (BDF2 may overshoot the
    #                                             rest state by less than the tolerance)


def test_resolved_channels_keep_the_balance():
    sc = scene({"kind": "blocks", "count": 2, "length": 4e-3, "width": 8e-3, "gap": 1e-3,
                "channel_depth": 2e-5, "treatment": "resolved"},
               surface={"model": "exponential", "beta": 0.3, "u0": 2e-6}, end=100.0)
    film, levels, _ = run_film(sc)
    v0 = film.fluid_volume(levels[0].u)
    lost = np.array([v0 - film.fluid_volume(lv.u) for lv in levels[1:]])
    out = np.array([lv.outflow for lv in levels[1:]])
    assert np.max(np.abs(out / lost - 1)) < 1e-6
