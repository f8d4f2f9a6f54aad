"""The reduced rigid method against the full transient, on a rough pad with a resolved channel."""

import pytest

from treadsim.fem import MPI
from treadsim.run import run_scene
from treadsim.scene import scene_from_dict


def _scene(method):
    return scene_from_dict({
        "geometry": {"kind": "blocks", "count": 2, "length": "5 mm", "width": "5 mm",
                     "gap": "1 mm", "channel_depth": "50 um", "treatment": "resolved"},
        "surface": {"model": "self-affine", "hurst": 0.8, "rms_height": "5.5 um",
                    "rms_slope": 0.37, "rolloff_wavenumber": "1e4 1/m"},
        "effects": {"block": "rigid"},
        "fluid": {"viscosity": "1.4 Pa*s"},
        "load": {"nominal_pressure": "0.16 MPa", "initial_separation": "100 um"},
        "time": {"end": "1e3 s", "milestones": ["30 um", "10 um", "3 um"]},
        "numerics": {"method": method, "time_tolerance": 1e-5},
    })


def test_reduced_method_matches_the_full_transient_within_one_percent(tmp_path):
    full = run_scene(_scene("full"), tmp_path / "full", MPI.COMM_WORLD, [], progress=False)
    reduced = run_scene(_scene("reduced"), tmp_path / "reduced", MPI.COMM_WORLD, [],
                        progress=False)
    assert full["effects"]["contact"]["choice"] == "persson"
    assert full["effects"]["flow_factor"]["choice"] == "bruggeman"
    for group in ("separation", "contact_fraction_of_final"):
        for key, t in full["milestones"][group].items():
            assert t is not None, (group, key)
            assert reduced["milestones"][group][key] == pytest.approx(t, rel=0.01), (group, key)
