"""The compliant block serial against ``mpiexec -n 2``: the same timeseries to 1e-8 relative."""

import textwrap

import pytest

from conftest import serial_and_two_ranks, worst_rank_difference

SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {tests!r})
    from compliant_cases import compliant_scene
    from treadsim.fem import MPI
    from treadsim.run import run_scene
    sc = compliant_scene(time={{"start": 1e-9, "end": 1e3, "outputs": [1e-3, 1.0]}},
                         geometry={{"kind": "rectangle", "length": "25 mm", "width": "10 mm",
                                   "drained_sides": ["x-", "x+", "y-"]}})
    run_scene(sc, sys.argv[1], MPI.COMM_WORLD, [])
""")

@pytest.mark.mpi
def test_serial_and_two_ranks_agree(tmp_path):
    one, two = serial_and_two_ranks(SCRIPT, tmp_path, timeout=900)
    worst, key = worst_rank_difference(one, two)
    assert worst < 1e-8, key
    print(f"serial vs 2 ranks: worst relative difference {worst:.3g} over "
          f"{len(one['time_s'])} rows")
    assert (tmp_path / "n2" / "centre_line.png").exists()
