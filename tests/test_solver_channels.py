"""Resolved channels: as their depth grows, the blocks squeeze out as if the channel drained."""

import numpy as np
import pytest

from solver_cases import film_for, rate_at, scene


@pytest.mark.slow
def test_resolved_channel_approaches_drained_channel():
    block, gap, width, u = 4e-3, 1e-3, 8e-3, 1e-5
    drained = film_for(scene({"kind": "rectangle", "length": block, "width": width},
                             degree=2))
    reference = rate_at(drained, u)
    gaps = []
    for depth in (1e-6, 1e-5, 1e-4, 1e-3):
        film = film_for(scene({"kind": "blocks", "count": 2, "length": block, "width": width,
                               "gap": gap, "channel_depth": depth, "treatment": "resolved"},
                              degree=2))
        gaps.append(abs(rate_at(film, u) / reference - 1))
    assert np.all(np.diff(gaps) < 0), gaps  # monotone approach
    assert gaps[0] > 0.3, gaps  # a shallow channel barely drains: the pair acts as one block
    assert gaps[-1] < 2e-3, gaps
