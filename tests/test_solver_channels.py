"""Resolved channels: as their depth grows, the blocks squeeze out as if the channel drained."""

import numpy as np

from solver_standin import channel_pad, rate_at, rectangle_pad, smooth_closures


def test_resolved_channel_approaches_drained_channel():
    from treadsim.solvers.options import DEFAULTS
    from treadsim.solvers.rigid import RigidFilm

    block, gap, length, u = 4e-3, 1e-3, 8e-3, 1e-5
    drained = RigidFilm(rectangle_pad(block, length, 4, ny=8), smooth_closures(), 1.4, 1.6e5,
                        2, DEFAULTS)
    reference = rate_at(drained, u)
    gaps = []
    for depth in (1e-6, 1e-5, 1e-4, 1e-3):
        film = RigidFilm(channel_pad(block, gap, depth, length, 4), smooth_closures(), 1.4,
                         1.6e5, 2, DEFAULTS)
        gaps.append(abs(rate_at(film, u) / reference - 1))
    assert np.all(np.diff(gaps) < 0)  # monotone approach
    assert gaps[0] > 0.3  # a shallow channel barely drains: the pair acts as one block
    assert gaps[-1] < 2e-3
