"""A 2-level grooves pad with level 2 resolved and with level 2 homogenized (reduced method)."""

import time

import pytest

from treadsim.fem import MPI
from treadsim.run import run_scene
from treadsim.scene import scene_from_dict


def _pad(treatment):
    return scene_from_dict({
        "geometry": {"kind": "grooves", "length": "20 mm", "width": "10 mm", "levels": [
            {"pitch": "10 mm", "channel_width": "2 mm", "channel_depth": "2 mm",
             "treatment": "drained"},
            {"pitch": "0.5 mm", "channel_width": "0.1 mm", "channel_depth": "20 um",
             "treatment": treatment}]},
        "surface": {"model": "exponential", "beta": 0.5, "u0": "0.1 um"},
        "effects": {"block": "rigid"},
        "fluid": {"viscosity": "1.4 Pa*s"},
        "load": {"nominal_pressure": "0.16 MPa", "initial_separation": "50 um"},
        "time": {"end": "1e4 s", "milestones": ["10 um", "3 um", "1 um"]},
    })


@pytest.mark.slow
def test_homogenized_level_matches_the_resolved_one_and_is_faster(tmp_path):
    runs = {}
    for treatment in ("resolved", "homogenized"):
        t0 = time.perf_counter()
        summary = run_scene(_pad(treatment), tmp_path / treatment, MPI.COMM_WORLD, [],
                            progress=False).summary
        runs[treatment] = (summary, time.perf_counter() - t0)
    (res, t_res), (hom, t_hom) = runs["resolved"], runs["homogenized"]
    for sep, t in res["milestones"]["separation"].items():
        assert t is not None
        # stated tolerance: 3 % on every milestone time (pitch 0.5 mm in 9 mm blocks)
        assert hom["milestones"]["separation"][sep] == pytest.approx(t, rel=0.03), sep
    for frac in ("0.5", "0.9"):
        assert hom["milestones"]["contact_fraction_of_final"][frac] == pytest.approx(
            res["milestones"]["contact_fraction_of_final"][frac], rel=0.03)
    assert hom["dofs"] < res["dofs"] / 5
    assert t_hom < t_res
    # the channels speed the squeeze-out up: without level 2 the 1 um milestone comes later
    absent = run_scene(_pad("absent"), tmp_path / "absent", MPI.COMM_WORLD, [],
                       progress=False).summary
    assert absent["milestones"]["separation"]["1e-06"] > 3 * res["milestones"]["separation"]["1e-06"]
