"""A sliding crowned pad with mass-conserving cavitation, serial against ``mpiexec -n 2``:
the same timeseries (theta's columns too) to 1e-8 relative."""

import textwrap

import numpy as np
import pytest

from conftest import serial_and_two_ranks, worst_rank_difference

SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {tests!r})
    from sliding_cases import CROWN_GAP, CROWN_RADIUS, U, W
    from sliding_cases import cavitating_strip_scene as strip_scene
    from treadsim.fem import MPI
    from treadsim.run import run_scene
    sc = strip_scene({{"kind": "crown", "crown_radius": CROWN_RADIUS}}, CROWN_GAP, 0.0, 2.0,
                     time=(1e-2, 1.0 + W / U))
    run_scene(sc, sys.argv[1], MPI.COMM_WORLD, [], progress=False)
""")


@pytest.mark.mpi
def test_serial_and_two_ranks_cavitate_alike(tmp_path):
    one, two = serial_and_two_ranks(SCRIPT, tmp_path)
    assert len(one["time_s"]) > 20
    assert one["cavitated_area_ratio"][-1] > 0.3
    # held still before the start, the normal force is round-off: its ratio is noise there
    loaded = one["normal_force_n"] > 1e-9 * np.max(one["normal_force_n"])
    one["friction_coefficient"] = np.where(loaded, one["friction_coefficient"], np.nan)
    two["friction_coefficient"] = np.where(loaded, two["friction_coefficient"], np.nan)
    # the cavity's p is p_cav = 0 up to round-off: pressures on the peak's scale
    worst, key = worst_rank_difference(one, two, scale_of=lambda key: (
        "max_fluid_pressure_pa" if key.endswith("fluid_pressure_pa") else key))
    assert worst < 1e-8, key


COMPLIANT_SCRIPT = textwrap.dedent("""
    import dataclasses
    import sys
    sys.path.insert(0, {tests!r})
    from sliding_cases import CROWN_GAP, CROWN_RADIUS, U, W
    from sliding_cases import cavitating_strip_scene as strip_scene
    from treadsim.fem import MPI
    from treadsim.run import run_scene
    sc = strip_scene({{"kind": "crown", "crown_radius": CROWN_RADIUS}}, CROWN_GAP, 0.0, 4.0,
                     time=(1e-2, 1.0 + 0.5 * W / U))
    sc = dataclasses.replace(sc, effects=dataclasses.replace(sc.effects, block="compliant"))
    run_scene(sc, sys.argv[1], MPI.COMM_WORLD, [], progress=False, modulus_scale=1e3)
""")


@pytest.mark.mpi
def test_a_cavitating_compliant_layer_serial_and_two_ranks_alike(tmp_path):
    one, two = serial_and_two_ranks(COMPLIANT_SCRIPT, tmp_path)
    assert one["cavitated_area_ratio"][-1] > 0.3
    loaded = one["normal_force_n"] > 1e-9 * np.max(one["normal_force_n"])  # as above
    for run in (one, two):
        run["friction_coefficient"] = np.where(loaded, run["friction_coefficient"], np.nan)
    worst, key = worst_rank_difference(one, two, scale_of=lambda key: (
        "max_fluid_pressure_pa" if key.endswith("fluid_pressure_pa") else key))
    assert worst < 1e-8, key
