"""Shared test helpers: running treadsim as a user does, serial or under ``mpiexec -n 2``."""

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "studies" / "scenes"


_running = None
"""The test item pytest is running (set by ``pytest_runtest_protocol``), else None."""


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    global _running
    _running = item
    try:
        return (yield)
    finally:
        _running = None


def require_mpi_mark(item) -> None:
    """Fail unless ``item`` (a running test) carries ``@pytest.mark.mpi``: `make check`
    deselects the tests that start mpiexec by that mark."""
    if item is None:
        pytest.fail("mpiexec started outside a running test", pytrace=False)
    if item.get_closest_marker("mpi") is None:
        pytest.fail(f"{item.nodeid} starts mpiexec but is not marked @pytest.mark.mpi "
                    "(for a parametrized case: pytest.param(..., marks=pytest.mark.mpi))",
                    pytrace=False)


def mpiexec() -> str:
    """The mpiexec that belongs to this Python (the wheel's, in the venv), else PATH's; every
    command under mpiexec gets it here, so only from a test marked ``mpi``."""
    require_mpi_mark(_running)
    here = Path(sys.executable).parent / "mpiexec"
    found = str(here) if here.exists() else shutil.which("mpiexec")
    if not found:
        pytest.fail("mpiexec not found: the MPI tests need it (it comes with the fem extra)")
    return found


def _env():
    env = dict(os.environ)
    # Debian's Open MPI refuses root without these; harmless for MPICH.
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    env.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
    return env


OPEN_MPI_EXIT_REPORT = "detected that one or more processes exited with non-zero status"


def own_lines(stderr: str) -> list[str]:
    """treadsim's own stderr lines under ``mpiexec``: without the block (between two dashed
    lines) that Open MPI's launcher prints for any non-zero exit status of a rank. No program
    can switch that report off: PRRTE's ``prte_execute_quiet`` leaves it, and
    ``state_base_error_non_zero_exit = 0`` makes the launcher exit 0 instead (docker/README.md)."""
    lines, block = [], None
    for line in stderr.strip().splitlines():
        dashes = len(line) > 20 and set(line.strip()) == {"-"}
        if block is None and dashes:
            block = [line]
        elif block is not None:
            block.append(line)
            if dashes:
                if not any(OPEN_MPI_EXIT_REPORT in b for b in block):
                    lines += block
                block = None
        else:
            lines.append(line)
    return lines + (block or [])


def run_cli(*args, ranks: int = 1, cwd=None, timeout=600) -> subprocess.CompletedProcess:
    """Run ``python -m treadsim ARGS`` (under ``mpiexec -n ranks`` when ranks > 1)."""
    cmd = [sys.executable, "-m", "treadsim", *map(str, args)]
    if ranks > 1:
        cmd = [mpiexec(), "-n", str(ranks), *cmd]
    return _run_in_own_session(cmd, cwd or ROOT, timeout)


def _run_in_own_session(cmd: list[str], cwd, timeout: float) -> subprocess.CompletedProcess:
    """``subprocess.run(cmd)`` with its output captured, in a session of its own: a launcher
    killed at the timeout takes all its ranks with it (the whole group), and its clean-up
    cannot signal pytest's own process group (an MPICH proxy orphaned by a killed mpiexec
    terminates its group)."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=cwd, env=_env(), start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def run_python(script: str, *args, ranks: int = 1, timeout=600) -> subprocess.CompletedProcess:
    """Run a Python file (under ``mpiexec -n ranks`` when ranks > 1)."""
    cmd = [sys.executable, str(script), *map(str, args)]
    if ranks > 1:
        cmd = [mpiexec(), "-n", str(ranks), *cmd]
    return _run_in_own_session(cmd, ROOT, timeout)


def viscosity_sweep_study(metrics: list[str], values: str) -> str:
    """A study file: a smooth rigid 10 mm strip drained at x- and x+, swept over
    ``fluid.viscosity`` (``values``, a TOML list), collecting ``metrics``."""
    return f"""
title = "viscosity sweep of a smooth strip"
metrics = {metrics!r}

[base.geometry]
kind = "rectangle"
length = "10 mm"
width = "10 mm"
drained_sides = ["x-", "x+"]

[base.effects]
block = "rigid"

[base.load]
nominal_pressure = "0.1 MPa"
initial_separation = "50 um"

[base.time]
end = "1e3 s"

[base.numerics]
mesh_size = 0.25

[[sweep]]
key = "fluid.viscosity"
values = {values}
""".replace("'", '"')


def read_series(path) -> dict:
    """The columns of a timeseries.csv as float arrays (empty cells: NaN)."""
    import csv

    import numpy as np

    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) if r[k] else np.nan for r in rows]) for k in rows[0]}


def serial_and_two_ranks(script_text: str, tmp_path, timeout=600) -> tuple[dict, dict]:
    """Run a Python script (its argv[1]: an output folder; ``{tests}`` in it: this folder)
    serial and under ``mpiexec -n 2``; returns both runs' timeseries columns."""
    script = tmp_path / "case.py"
    script.write_text(script_text.format(tests=str(Path(__file__).parent)))
    for ranks in (1, 2):
        proc = run_python(script, tmp_path / f"n{ranks}", ranks=ranks, timeout=timeout)
        assert proc.returncode == 0, proc.stderr[-3000:]
    return (read_series(tmp_path / "n1" / "timeseries.csv"),
            read_series(tmp_path / "n2" / "timeseries.csv"))


ROUNDING_NOISE = {"volume_balance_error"}
"""Columns that are round-off (~1e-12) by construction; checked < 1e-6 elsewhere."""


def worst_rank_difference(one: dict, two: dict, scale_of=lambda key: key) -> tuple[float, str]:
    """(difference, column): the largest relative difference of any column (but
    ``ROUNDING_NOISE``) between two runs with equal rows, each column measured on the peak of
    column ``scale_of(key)``."""
    import numpy as np

    assert len(one["time_s"]) == len(two["time_s"])
    worst = (0.0, "")
    for key in one:
        if key in ROUNDING_NOISE or np.all(np.isnan(one[key])):
            continue
        scale = np.nanmax(np.abs(one[scale_of(key)])) or 1.0
        worst = max(worst, (float(np.nanmax(np.abs(one[key] - two[key])) / scale), key))
    return worst
