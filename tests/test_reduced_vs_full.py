"""The reduced rigid method against the full transient, on a rough pad with a resolved channel."""

import pytest

from treadsim.fem import MPI
from treadsim.run import run_scene
from conftest import SCENES
from treadsim.scene import load_scene


def _scene(method):
    """The shared rough pad, smaller and shorter for the test (5 mm blocks to 1e3 s)."""
    return load_scene(SCENES / "rough_channel.toml", [
        'geometry.length="5 mm"', 'geometry.width="5 mm"', 'time.end="1e3 s"',
        f'numerics.method="{method}"', "numerics.time_tolerance=1e-5"])


@pytest.mark.slow
def test_reduced_method_matches_the_full_transient_within_one_percent(tmp_path):
    full = run_scene(_scene("full"), tmp_path / "full", MPI.COMM_WORLD, [],
                     progress=False).summary
    reduced = run_scene(_scene("reduced"), tmp_path / "reduced", MPI.COMM_WORLD, [],
                        progress=False).summary
    assert full["effects"]["contact"]["choice"] == "persson"
    assert full["effects"]["flow_factor"]["choice"] == "bruggeman"
    for group in ("separation", "contact_fraction_of_final"):
        for key, t in full["milestones"][group].items():
            assert t is not None, (group, key)
            assert reduced["milestones"][group][key] == pytest.approx(t, rel=0.01), (group, key)
