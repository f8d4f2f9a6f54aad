"""A free tilt with a non-Newtonian film (docs/sliding.md, "The free tilt"; docs/rheology.md):
the plate's moment row carries the film's drag, whose power-law Couette stress K (U/h)^n has an
infinite derivative at rest (U = 0, n < 1). Before sliding the drag is zero and must stay out
of the row's Jacobian, or the first solve fails (a NaN, a failed factorization). Both blocks:
the run waits, then slides, and the friction's moment presses the leading edge down."""

import math

import pytest
from sliding_cases import STRIP, compliant_strip_run

from treadsim.fem import MPI
from treadsim.run import run_scene
from treadsim.scene import scene_from_dict

POWER_LAW = {"model": "power-law", "consistency": 10.0, "flow_index": 0.4}
"""A shear-thinning paste (K = 10 Pa s^n, n = 0.4), the mud's law without its yield stress."""


def _tilt_series(result):
    times = result.series["time_s"]
    return times, result.series["tilt_rad"]


@pytest.mark.parametrize("fluid", [POWER_LAW, dict(POWER_LAW, model="herschel-bulkley",
                                                   yield_stress=30.0)])
@pytest.mark.slow
def test_a_free_compliant_layer_in_a_shear_thinning_film_waits_then_tilts(fluid):
    """The compliant strip waiting 1 s, then sliding 5 mm: level while it waits (a symmetric
    strip at rest has no moment: its tilt is the mesh's asymmetry, under 1 % of the sliding one), tilted leading edge down once the friction acts."""
    result = compliant_strip_run(start=1.0, duration=5.0, fluid=fluid,
                                 block={"tilt": "free"},
                                 effects={"block": "compliant", "contact": "exponential",
                                          "cavitation": "none"})
    times, tilt = _tilt_series(result)
    resting = [abs(r) for t, r in zip(times, tilt) if t <= 1.0]
    assert all(math.isfinite(r) for r in tilt)
    assert tilt[-1] < 0.0, tilt[-1]
    assert resting and max(resting) < 0.01 * abs(tilt[-1]), (max(resting), tilt[-1])


@pytest.mark.slow
def test_a_free_rigid_strip_in_a_shear_thinning_film_waits_then_tilts():
    """The rigid smooth strip in force control, free about its centre: at rest it squeezes
    level; sliding, the friction's moment (6 mm below the plate) lowers its leading edge (at rest it drifts by the mesh's asymmetry, ~3 % of
    the tilt after 5 mm)."""
    scene = scene_from_dict({
        "geometry": dict(STRIP),
        "surface": {"model": "exponential", "beta": 0.5, "u0": "10 nm"},
        "fluid": POWER_LAW,
        "load": {"nominal_pressure": 0.16e6, "initial_separation": "20 um"},
        "block": {"tilt": "free"},
        "sliding": {"velocity": 1e-3, "start": 1.0},
        "friction": {"contact_coefficient": 0.5},
        "effects": {"block": "rigid", "cavitation": "none"},
        "numerics": {"mesh_size": 2.0, "time_tolerance": 1e-3},
        "time": {"start": 1e-6, "end": 6.0, "outputs": [1.0]}})
    result = run_scene(scene, None, MPI.COMM_WORLD, [], progress=False)
    times, tilt = _tilt_series(result)
    resting = [abs(r) for t, r in zip(times, tilt) if t <= 1.0]
    assert all(math.isfinite(r) for r in tilt)
    assert tilt[-1] < 0.0, tilt[-1]
    assert resting and max(resting) < 0.1 * abs(tilt[-1]), (max(resting), tilt[-1])
