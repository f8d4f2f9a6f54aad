"""Two ranks take the same steps as one and give the same numbers."""

import json
from pathlib import Path

import numpy as np
import pytest

from conftest import run_python

CASE = Path(__file__).parent / "solver_mpi_case.py"


@pytest.mark.mpi
def test_two_ranks_reproduce_the_serial_run():
    runs = []
    for ranks in (1, 2):
        done = run_python(CASE, ranks=ranks)
        assert done.returncode == 0, done.stderr[-2000:]
        runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
    serial, parallel = runs
    np.testing.assert_allclose(parallel["t"], serial["t"], rtol=1e-10)  # same steps, to round-off
    assert [e[2] for e in serial["log"]] == [e[2] for e in parallel["log"]]
    np.testing.assert_allclose(parallel["u"], serial["u"], rtol=1e-8)
    np.testing.assert_allclose(parallel["outflow"][1:], serial["outflow"][1:], rtol=1e-8)
    assert abs(parallel["pressure"] - serial["pressure"]) < 1e-8 * 1.6e5  # p0 = 0.16 MPa
