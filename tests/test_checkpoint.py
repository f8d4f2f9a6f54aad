"""Checkpoints: a run stopped after its third snapshot and resumed (``treadsim run --resume``)
gives the time series of the same run left alone: the rigid block serial and under mpiexec -n
2, the compliant layer serial."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import ROOT, _env, mpiexec, own_lines, read_series, run_cli

SCENE = """
[geometry]
kind = "rectangle"
length = "10 mm"
width = "10 mm"
drained_sides = ["x-", "x+"]
[effects]
block = "rigid"
[fluid]
viscosity = 1.0
[load]
nominal_pressure = "0.1 MPa"
initial_separation = "50 um"
[time]
end = "100 s"
outputs = [1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0]
[numerics]
mesh_size = 0.5
method = "full"
time_tolerance = 1e-5
"""
"""A smooth strip by the full method: ~150 steps, the third output (1e-2 s) at about a third."""
COMPLIANT = """
[geometry]
kind = "rectangle"
length = "25 mm"
width = "10 mm"
drained_sides = ["x-", "x+"]
[rubber]
youngs_modulus = 5e6
thickness = 6e-3
[surface]
model = "exponential"
beta = 0.5
u0 = "10 nm"
[fluid]
viscosity = 1e-3
[load]
nominal_pressure = 1.6e5
initial_separation = "1 mm"
[time]
start = 1e-9
end = 1e2
outputs = [1e-7, 1e-5, 1e-3, 1e-1, 10.0]
[effects]
block = "compliant"
[numerics]
time_tolerance = 1e-3
"""
"""A compliant layer (nodal u, p and the plate stress; centre-line profiles): ~180 steps."""
CAVITATING = """
[geometry]
kind = "rectangle"
length = "10 mm"
width = "10 mm"
drained_sides = ["x-", "x+"]
[geometry.shape]
kind = "crown"
crown_radius = "1 m"
[effects]
block = "rigid"
cavitation = "mass-conserving"
[fluid]
viscosity = 0.1
cavitation_pressure = 0.0
[sliding]
velocity = "10 mm/s"
[load]
nominal_pressure = "0.1 MPa"
initial_separation = "20 um"
[time]
end = "2 s"
outputs = [1e-3, 1e-2, 0.1, 0.5, 1.0]
[numerics]
mesh_size = 2
"""
"""A crowned block sliding with mass-conserving cavitation (the fluid fraction's part and its
BDF history of theta h, solvers/cavitation.py): ~100 steps, a third of the pad cavitated."""
THIRD_OUTPUT = {"rigid": 1e-2, "compliant": 1e-3, "cavitating": 0.1}


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    """name -> scene file."""
    folder = tmp_path_factory.mktemp("scenes")
    texts = {"rigid": SCENE, "compliant": COMPLIANT, "cavitating": CAVITATING}
    for name, text in texts.items():
        (folder / f"{name}.toml").write_text(text)
    return {name: folder / f"{name}.toml" for name in texts}


@pytest.fixture(scope="module")
def scene(scenes):
    return scenes["rigid"]


@pytest.fixture(scope="module")
def left_alone(scenes, tmp_path_factory):
    """(scene name, ranks) -> the output folder of the run left alone (made on first use)."""
    runs = {}

    def get(name, ranks):
        if (name, ranks) not in runs:
            out = tmp_path_factory.mktemp(f"alone-{name}-{ranks}") / "out"
            r = run_cli("run", scenes[name], "-o", out, ranks=ranks)
            assert r.returncode == 0, r.stderr
            runs[name, ranks] = out
        return runs[name, ranks]

    return get


def _cmd(*args, ranks=1):
    cmd = [sys.executable, "-m", "treadsim", *map(str, args)]
    return [mpiexec(), "-n", str(ranks), *cmd] if ranks > 1 else cmd


def _approx(value, rtol: float):
    """``value`` (a summary entry: numbers in dicts and lists) compared to ``rtol``."""
    if isinstance(value, dict):
        return {k: _approx(v, rtol) for k, v in value.items()}
    if isinstance(value, list):
        return [_approx(v, rtol) for v in value]
    if isinstance(value, float):
        return pytest.approx(value, rel=rtol, abs=0)
    return value


def _checkpoint_at(out, t: float) -> bool:
    """Whether a complete checkpoint of time >= ``t`` (s) is in ``out``."""
    for path in out.glob("checkpoint/*/complete.json"):
        try:
            if json.loads(path.read_text())["time_s"] >= t * (1 - 1e-9):
                return True
        except (OSError, ValueError):
            pass  # removed by a newer one meanwhile
    return False


@pytest.mark.parametrize("name, ranks, sig", [
    ("rigid", 1, signal.SIGTERM),  # the checkpoint written as the run stops
    ("rigid", 1, signal.SIGKILL),  # no chance to write one: the third output's checkpoint
    ("compliant", 1, signal.SIGTERM),
    ("cavitating", 1, signal.SIGTERM),
    pytest.param("rigid", 2, signal.SIGTERM, marks=pytest.mark.mpi),
])
@pytest.mark.slow
def test_a_stopped_run_resumed_gives_the_run_left_alone(scenes, left_alone, tmp_path, name,
                                                        ranks, sig):
    alone, third = left_alone(name, ranks), THIRD_OUTPUT[name]
    out = tmp_path / "out"
    proc = subprocess.Popen(_cmd("run", scenes[name], "-o", out, ranks=ranks), cwd=ROOT,
                            env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    deadline = time.time() + 300
    while not _checkpoint_at(out, third) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    if ranks == 1:
        assert proc.returncode == (143 if sig == signal.SIGTERM else -9), err
    assert not (out / "summary.json").exists(), "the run must be stopped before its end"
    stopped_rows = len(read_series(out / "timeseries.csv")["time_s"])

    r = run_cli("run", "--resume", out, ranks=ranks)
    assert r.returncode == 0, r.stderr
    one, two = read_series(alone / "timeseries.csv"), read_series(out / "timeseries.csv")
    assert len(two["time_s"]) == len(one["time_s"]) > stopped_rows
    # serial: the same numbers; two ranks: two runs left alone differ by ~1e-12 already (the
    # order of the sums over the ranks varies), and the adaptive steps carry it on
    rtol = 1e-12 if ranks == 1 else 1e-9
    for key in one:
        assert np.allclose(two[key], one[key], rtol=rtol, atol=0, equal_nan=True), key
    s_one = json.loads((alone / "summary.json").read_text())
    s_two = json.loads((out / "summary.json").read_text())
    for key in ("status", "steps", "rejected_steps", "snes_iterations"):
        assert s_two[key] == s_one[key], key
    for key in ("milestones", "final"):  # numbers: to the same rtol as the series
        assert s_two[key] == _approx(s_one[key], rtol), key
    resumed_at = s_two["resumed"]["at_s"]
    assert len(resumed_at) == 1 and resumed_at[0] >= third * (1 - 1e-9)
    if sig == signal.SIGKILL:  # no later checkpoint than the third output's
        assert resumed_at[0] == pytest.approx(third, rel=1e-9)
    assert not (out / "checkpoint").exists() and not (out / ".lock").exists()
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in alone.iterdir())
    again = run_cli("run", "--resume", out)
    assert again.returncode == 2
    assert again.stderr.strip().splitlines() == [
        f"treadsim run: error: --resume {out}: holds a finished run (summary.json): nothing "
        "to resume"]


def test_resume_refuses_what_it_cannot_go_on_with(scene, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    r = run_cli("run", "--resume", empty)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        f"treadsim run: error: --resume {empty}: holds no checkpoint (a run writes one at each "
        "time.outputs time, every 600 s and when stopped; the reduced method writes none): "
        "nothing to resume"]
    both = run_cli("run", scene, "--resume", empty, "--set", "fluid.viscosity=2")
    assert both.returncode == 2 and both.stderr.strip().splitlines() == [
        f"treadsim run: error: --resume {empty}: goes on with the run stored there: give no "
        "SCENE, --set"]
    none = run_cli("run")
    assert none.returncode == 2 and none.stderr.strip().splitlines() == [
        "treadsim run: error: SCENE is required (a scene file), or --resume DIR"]


@pytest.mark.mpi
def test_resume_refuses_other_ranks_a_changed_scene_and_new_petsc_options(tmp_path):
    scene, out = tmp_path / "strip.toml", tmp_path / "out"
    scene.write_text(SCENE)
    proc = subprocess.Popen(_cmd("run", scene, "-o", out), cwd=ROOT, env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while not _checkpoint_at(out, 1e-4) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=120) == 143
    two = run_cli("run", "--resume", out, ranks=2)
    assert two.returncode == 2 and own_lines(two.stderr) == [
        f"treadsim run: error: --resume {out}: the checkpoint was written by 1 rank(s): "
        "resume it with mpiexec -n 1 (this is 2)"]
    petsc = run_cli("run", "--resume", out, "--", "-snes_monitor")
    assert petsc.returncode == 2 and petsc.stderr.strip().splitlines() == [
        f"treadsim run: error: --resume {out}: the run goes on with its own PETSc options "
        "(none): give none after --"]
    scene.write_text(SCENE.replace("viscosity = 1.0", "viscosity = 2.0"))
    changed = run_cli("run", "--resume", out)
    assert changed.returncode == 2 and changed.stderr.strip().splitlines() == [
        f"treadsim run: error: --resume {out}: the scene file {scene} changed since the run "
        "started: restore it, or start a new run"]
    assert (out / "checkpoint").is_dir() and not (out / "summary.json").exists()


def _damage(path, how: str) -> None:
    """A checkpoint file truncated (BadZipFile) or replaced by one holding a pickled object
    (ValueError with allow_pickle=False)."""
    if how == "truncated":
        with open(path, "r+b") as fh:
            fh.truncate(path.stat().st_size // 2)
    else:
        np.savez(path, __tree__=np.array([{"state": 1}], dtype=object))


@pytest.mark.parametrize("how, ranks", [
    ("truncated", 1), ("pickled", 1),
    pytest.param("truncated", 2, marks=[pytest.mark.mpi, pytest.mark.slow]),
])
def test_a_damaged_checkpoint_falls_back_to_the_one_before(scene, left_alone, tmp_path, how,
                                                           ranks):
    """The last two complete checkpoints are kept. When the last does not read back on some
    rank (the last rank's file damaged), the resume goes on from the one before with one
    warning line and gives the run left alone; when neither reads back it is one line, exit
    2, and the checkpoints stay."""
    import shutil

    alone = left_alone("rigid", ranks)
    out = tmp_path / "out"
    proc = subprocess.Popen(_cmd("run", scene, "-o", out, ranks=ranks), cwd=ROOT, env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while not _checkpoint_at(out, THIRD_OUTPUT["rigid"]) and proc.poll() is None and \
            time.time() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert not (out / "summary.json").exists(), err
    kept = sorted(p.parent for p in out.glob("checkpoint/*/complete.json"))
    assert len(kept) == 2
    older = json.loads((kept[0] / "complete.json").read_text())["time_s"]
    assert older == pytest.approx(THIRD_OUTPUT["rigid"], rel=1e-9)
    neither = tmp_path / "neither"
    shutil.copytree(out, neither)
    _damage(kept[1] / f"rank-{ranks - 1}.npz", how)

    r = run_cli("run", "--resume", out, ranks=ranks)
    assert r.returncode == 0, r.stderr
    error = "BadZipFile" if how == "truncated" else "ValueError"
    lines = own_lines(r.stderr)
    assert len(lines) == 1 and lines[0].startswith(
        f"treadsim run: warning: --resume {out}: checkpoint {kept[1].name} rank {ranks - 1}: "
        f"{error}: "), r.stderr
    assert lines[0].endswith(f": resuming from the one before ({kept[0].name}, t = "
                             f"{older:.6g} s)")
    assert json.loads((out / "summary.json").read_text())["resumed"]["at_s"] == [older]
    one, two = read_series(alone / "timeseries.csv"), read_series(out / "timeseries.csv")
    rtol = 1e-12 if ranks == 1 else 1e-9
    for key in one:
        assert np.allclose(two[key], one[key], rtol=rtol, atol=0, equal_nan=True), key

    for folder in kept:
        _damage(neither / "checkpoint" / folder.name / f"rank-{ranks - 1}.npz", how)
    r = run_cli("run", "--resume", neither, ranks=ranks)
    assert r.returncode == 2
    lines = own_lines(r.stderr)
    assert len(lines) == 1 and lines[0].startswith(
        f"treadsim run: error: --resume {neither}: no checkpoint reads back: "
        f"{kept[1].name} rank {ranks - 1}: "), r.stderr
    assert f"; {kept[0].name} rank {ranks - 1}: " in lines[0]
    assert len(list(neither.glob("checkpoint/*/complete.json"))) == 2
