"""A sliding tilted pad under force control, and a sliding compliant layer, serial against
``mpiexec -n 2``: the same timeseries (the sliding columns too) to 1e-8 relative."""

import textwrap

import pytest

from conftest import serial_and_two_ranks, worst_rank_difference

SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {tests!r})
    from sliding_cases import strip_scene
    from treadsim.fem import MPI
    from treadsim.run import run_scene
    sc = strip_scene({{"kind": "tilt", "rise": 20e-6}}, mode="force", u=10e-6, start=5.0,
                     time=(1e-3, 30.0), mesh_size=4.0)
    run_scene(sc, sys.argv[1], MPI.COMM_WORLD, [], progress=False)
""")


@pytest.mark.mpi
def test_serial_and_two_ranks_slide_alike(tmp_path):
    one, two = serial_and_two_ranks(SCRIPT, tmp_path)
    assert len(one["time_s"]) > 20
    assert one["sliding_distance_m"][-1] > 0.02
    worst, key = worst_rank_difference(one, two)
    assert worst < 1e-8, key
    assert (tmp_path / "n2" / "friction.png").exists()


COMPLIANT_SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {tests!r})
    from sliding_cases import L, U, compliant_strip_run
    compliant_strip_run(sys.argv[1], duration=0.3 * L / U)
""")


@pytest.mark.mpi
def test_a_sliding_compliant_layer_serial_and_two_ranks_alike(tmp_path):
    one, two = serial_and_two_ranks(COMPLIANT_SCRIPT, tmp_path)
    assert len(one["time_s"]) > 20
    assert one["sliding_distance_m"][-1] > 0.005
    worst, key = worst_rank_difference(one, two)
    assert worst < 1e-8, key


TILT_SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {tests!r})
    from sliding_cases import W, strip_scene
    from treadsim.fem import MPI
    from treadsim.run import run_scene
    sc = strip_scene({{"kind": "flat"}}, mode="force", u=10e-6, start=5.0, time=(1e-3, 30.0),
                     mesh_size=4.0, block={{"tilt": "free", "pivot_offset": 0.08 * W}})
    run_scene(sc, sys.argv[1], MPI.COMM_WORLD, [], progress=False)
""")


@pytest.mark.mpi
def test_a_free_tilt_serial_and_two_ranks_alike(tmp_path):
    one, two = serial_and_two_ranks(TILT_SCRIPT, tmp_path)
    assert len(one["time_s"]) > 20
    assert one["tilt_rad"][-1] > 1e-5  # the pivot behind the centre: the inlet rises
    worst, key = worst_rank_difference(one, two)
    assert worst < 1e-8, key


COMPLIANT_TILT_SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {tests!r})
    from sliding_cases import L, U, compliant_strip_run
    compliant_strip_run(sys.argv[1], duration=0.3 * L / U, block={{"tilt": "free"}})
""")


@pytest.mark.mpi
def test_a_compliant_layer_free_to_tilt_serial_and_two_ranks_alike(tmp_path):
    one, two = serial_and_two_ranks(COMPLIANT_TILT_SCRIPT, tmp_path)
    assert one["tilt_rad"][-1] < -1e-5  # the friction's moment: the leading edge down
    worst, key = worst_rank_difference(one, two)
    assert worst < 1e-8, key
