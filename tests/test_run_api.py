"""The one run driver from Python: ``treadsim.run``, Ctrl-C between steps, PETSc options."""

import csv
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

RAW = {"geometry": {"kind": "rectangle", "length": "10 mm", "width": "20 mm",
                    "drained_sides": ["x-", "x+", "y-"]},
       "surface": {"model": "exponential", "beta": 0.3, "u0": "2 um"},
       "fluid": {"viscosity": 1.4},
       "load": {"nominal_pressure": 1.6e5, "initial_separation": 1e-4},
       "time": {"end": 1e4, "outputs": [1.0]},
       "effects": {"block": "rigid"},
       "numerics": {"mesh_size": 2.0, "method": "full"}}


def _scene(**numerics):
    from treadsim.scene import scene_from_dict

    return scene_from_dict({**RAW, "numerics": RAW["numerics"] | numerics})


def test_package_import_leaves_dolfinx_alone_and_run_is_callable():
    """``import treadsim`` does not import dolfinx; ``treadsim.run`` and
    ``treadsim.load_scene`` are there (the module ``treadsim.run`` is the function)."""
    code = ("import sys, treadsim; assert 'dolfinx' not in sys.modules; "
            "f = treadsim.load_scene; assert 'dolfinx' not in sys.modules; "
            "import treadsim.run; assert callable(treadsim.run); print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=120)
    assert out.stdout.strip() == "ok", out.stderr


@pytest.mark.slow
def test_run_without_a_folder_returns_the_series_and_the_summary(tmp_path):
    """``treadsim.run(scene)`` writes nothing and gives the same numbers as the folder run."""
    import treadsim

    sc = _scene()
    bare = treadsim.run(sc)
    written = treadsim.run(sc, tmp_path)
    assert bare.outdir is None and list(tmp_path.iterdir())
    with open(tmp_path / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    u = np.array([float(r["separation_m"]) for r in rows])
    assert np.array_equal(bare.series["separation_m"], u)
    assert np.array_equal(written.series["time_s"], bare.series["time_s"])
    assert bare.summary["final"] == written.summary["final"]
    assert bare.series["time_s"][-1] == pytest.approx(1e4, rel=1e-12)


def test_interrupt_stops_a_full_run_after_the_rows_so_far(tmp_path, monkeypatch):
    """A SIGINT during a step (here from inside the fifth Newton solve, where PETSc would
    swallow an exception) stops the loop before the next attempt: ``Interrupted`` with exit
    code 130, every accepted level in timeseries.csv, no summary."""
    from treadsim.solvers.rigid import RigidFilm

    info, calls = _signalled_run(monkeypatch, tmp_path, RigidFilm, "solve_step", 5,
                                 signal.SIGINT)
    assert info.value.exit_code == 130
    assert calls == 5  # no attempt after the signalled one
    with open(tmp_path / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert 2 <= len(rows) <= 6  # t0 and the accepted steps of the 5 attempts, as they came
    assert float(rows[0]["time_s"]) == pytest.approx(_scene().time.start)
    assert not (tmp_path / "summary.json").exists()


def test_a_signal_within_a_newton_solve_ends_it_at_its_next_residual(tmp_path, monkeypatch):
    """A SIGTERM inside a solve (here at the 11th residual evaluation, the first of a
    step's Newton iterations) ends the solve there, not at its end or at the next step (a
    long solve, grid2 from 1 nm, went on for minutes after the signal): ``Interrupted`` with
    exit code 143 and no residual after the signalled one; the rows so far are written and
    their volume balance (film plus drain outflow) holds to 1e-9."""
    from treadsim.solvers.blocks import FilmBlock

    info, calls = _signalled_run(monkeypatch, tmp_path, FilmBlock, "_residual", 11,
                                 signal.SIGTERM)
    assert info.value.exit_code == 143
    assert calls == 11
    with open(tmp_path / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert 2 <= len(rows) < 11
    total = np.array([float(r["fluid_volume_m3"]) + float(r["drain_outflow_m3"]) for r in rows])
    assert np.max(np.abs(total / total[0] - 1)) < 1e-9
    assert not (tmp_path / "summary.json").exists()


@pytest.mark.slow
def test_misspelt_petsc_option_is_named_and_global_options_reach_petsc(tmp_path):
    """``-snes_rtoll`` (misspelt) is reported on stderr as unused; ``-options_left`` is
    PETSc's own (it prints its report at exit), not a solver's."""
    toml = tmp_path / "s.toml"
    toml.write_text('[geometry]\nkind = "rectangle"\nlength = "10 mm"\nwidth = "20 mm"\n'
                    '[fluid]\nviscosity = 1.4\n[load]\nnominal_pressure = 1.6e5\n'
                    'initial_separation = 1e-4\n[time]\nend = 1e2\n'
                    '[numerics]\nmesh_size = 2.0\nmethod = "full"\n')
    out = subprocess.run([sys.executable, "-m", "treadsim", "run", str(toml), "-o",
                          str(tmp_path / "out"), "--", "-snes_rtoll", "1e-8", "-options_left"],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "-snes_rtoll" in out.stderr and "not used" in out.stderr
    assert "There are no unused options" in out.stdout + out.stderr


def _signalled_run(monkeypatch, outdir, cls, method: str, at: int, signum):
    """Run ``_scene()`` into ``outdir`` with ``cls.method`` sending ``signum`` to this
    process on its ``at``-th call; returns (the ``Interrupted`` it raised, the calls made).
    The signal handlers and the interrupt flag are put back afterwards."""
    from treadsim import interrupt
    from treadsim.fem import MPI
    from treadsim.run import run_scene

    real, calls = getattr(cls, method), {"n": 0}

    def signalled(self, *args):
        calls["n"] += 1
        if calls["n"] == at:
            os.kill(os.getpid(), signum)
        return real(self, *args)

    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    monkeypatch.setattr(cls, method, signalled)
    interrupt.install()
    try:
        with pytest.raises(interrupt.Interrupted) as info:
            run_scene(_scene(), outdir, MPI.COMM_WORLD, [], progress=False)
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        interrupt._requested = None  # the flag of the signal this test sent
    return info, calls["n"]
