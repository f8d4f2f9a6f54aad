"""Shared test helpers: running treadsim as a user does, serial or under ``mpiexec -n 2``."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "studies" / "scenes"


def mpiexec() -> str:
    """The mpiexec that belongs to this Python (the wheel's, in the venv), else PATH's."""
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


def run_cli(*args, ranks: int = 1, cwd=None, timeout=600) -> subprocess.CompletedProcess:
    """Run ``python -m treadsim ARGS`` (under ``mpiexec -n ranks`` when ranks > 1)."""
    cmd = [sys.executable, "-m", "treadsim", *map(str, args)]
    if ranks > 1:
        cmd = [mpiexec(), "-n", str(ranks), *cmd]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd or ROOT, env=_env(),
                          timeout=timeout)


def run_python(script: str, *args, ranks: int = 1, timeout=600) -> subprocess.CompletedProcess:
    """Run a Python file (under ``mpiexec -n ranks`` when ranks > 1)."""
    cmd = [sys.executable, str(script), *map(str, args)]
    if ranks > 1:
        cmd = [mpiexec(), "-n", str(ranks), *cmd]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=_env(),
                          timeout=timeout)
