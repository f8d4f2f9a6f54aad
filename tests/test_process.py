"""The process side of the command line, as a user meets it (issue 12): signals, MPI errors,
locked and non-empty output folders, damaged study cases, exit codes, messages."""

import contextlib
import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from conftest import ROOT, SCENES, _env, mpiexec, own_lines, run_cli, viscosity_sweep_study

FULL = ["--set", 'numerics.method="full"', "--set", "numerics.time_tolerance=1e-7"]
"""Block4 by the full method at a tight step tolerance: rows from the first seconds on, and
a run of many minutes, so that a signal always finds it running."""
SLOW_BASE = (f'[base]\nfrom = "{SCENES / "block4.toml"}"\n'
             '[base.numerics]\ntime_tolerance = 1e-7\n')
"""The same as a study's base."""
STRIP = viscosity_sweep_study(["separation_at 1 s", "final_separation"], "[1e-3, 1.0, 10.0]")


def _start(tmp_path, *args, ranks=1, name="proc"):
    """``treadsim ARGS`` in the background, its output to files; returns the Popen."""
    cmd = [sys.executable, "-m", "treadsim", *map(str, args)]
    if ranks > 1:
        cmd = [mpiexec(), "-n", str(ranks), *cmd]
    out = open(tmp_path / f"{name}.out", "w")
    err = open(tmp_path / f"{name}.err", "w")
    proc = subprocess.Popen(cmd, cwd=ROOT, env=_env(), stdout=out, stderr=err)
    proc.files = (tmp_path / f"{name}.out", tmp_path / f"{name}.err")
    return proc


def _wait_for(condition, timeout=180.0, proc=None):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if condition():
            return
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"ended early ({proc.returncode}): {proc.files[1].read_text()[-2000:]}")
        time.sleep(0.05)
    pytest.fail("timed out waiting")


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _line_count(path) -> int:
    try:
        return path.read_text().count("\n")
    except FileNotFoundError:
        return 0


def _stop(proc, sig=signal.SIGINT, timeout=60):
    proc.send_signal(sig)
    rc = proc.wait(timeout=timeout)
    return rc, proc.files[0].read_text(), proc.files[1].read_text()


# --- item 1: SIGINT / SIGTERM -----------------------------------------------------------------

@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_item1_signal_stops_a_full_method_run_and_keeps_its_rows(tmp_path, sig, code):
    out = tmp_path / "out"
    proc = _start(tmp_path, "run", SCENES / "block4.toml", *FULL, "-o", out)
    _wait_for(lambda: _line_count(out / "timeseries.csv") >= 4, proc=proc)
    seen = _line_count(out / "timeseries.csv") - 1
    started = time.time()
    rc, _, err = _stop(proc, sig)
    assert time.time() - started < 30, "must stop promptly"
    assert rc == code
    assert err.strip().splitlines() == ["treadsim run: interrupted"]
    rows = _rows(out / "timeseries.csv")
    assert len(rows) >= seen
    assert all(r["snes_iterations"] not in ("", None) for r in rows)  # no torn last row
    times = [float(r["time_s"]) for r in rows]
    assert times == sorted(times) and times[0] == 1e-6
    assert not (out / ".lock").exists()


def _ranks_of(launcher: int) -> list[int]:
    """The ``python -m treadsim`` processes below ``launcher`` (mpiexec and its proxies)."""
    found, todo = [], [launcher]
    while todo:
        pid = todo.pop()
        for task in os.listdir(f"/proc/{pid}/task"):
            try:
                with open(f"/proc/{pid}/task/{task}/children") as fh:
                    todo += [int(k) for k in fh.read().split()]
            except OSError:
                pass
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                words = fh.read().split(b"\0")
        except OSError:
            continue
        if pid != launcher and b"-m" in words and b"treadsim" in words:
            found.append(pid)
    return found


@pytest.mark.mpi
def test_item1_sigterm_to_both_ranks_stops_them_together(tmp_path):
    """As a batch system stops a job: SIGTERM to every rank (Open MPI's mpiexec itself kills
    its ranks at once on SIGINT/SIGTERM; MPICH's forwards the signal)."""
    out = tmp_path / "out"
    proc = _start(tmp_path, "run", SCENES / "block4.toml", *FULL, "-o", out, ranks=2)
    _wait_for(lambda: _line_count(out / "timeseries.csv") >= 4, proc=proc)
    ranks = _ranks_of(proc.pid)
    assert len(ranks) == 2, ranks
    for pid in ranks:
        os.kill(pid, signal.SIGTERM)
    rc = proc.wait(timeout=60)
    err = proc.files[1].read_text()
    assert rc == 143, err
    assert own_lines(err) == ["treadsim run: interrupted"]
    assert len(_rows(out / "timeseries.csv")) >= 3


@pytest.mark.slow
def test_item1_interrupted_study_case_is_unfinished_and_resume_redoes_it(tmp_path):
    """Case 1 (reduced) finishes, case 2 (full, tiny steps) is interrupted: it is not recorded
    as failed, and --resume starts it again rather than skipping it."""
    study = tmp_path / "study.toml"
    study.write_text('metrics = ["final_separation"]\n' + SLOW_BASE +
                     '[[sweep]]\nkey = "numerics.method"\nvalues = ["reduced", "full"]\n')
    out = tmp_path / "out"
    proc = _start(tmp_path, "study", study, "-o", out)
    cases = out / "cases"

    def second_case_running(since=0.0):
        return len(list(cases.glob("*/result.json"))) == 1 and any(
            _line_count(p / "timeseries.csv") >= 3 and not (p / "result.json").exists()
            and (p / "timeseries.csv").stat().st_mtime > since for p in cases.glob("*"))

    _wait_for(second_case_running, proc=proc)
    rc, stdout, err = _stop(proc, signal.SIGINT)
    stopped = time.time()
    assert rc == 130 and err.strip().splitlines() == ["treadsim study: interrupted"]
    rows = _rows(out / "results.csv")
    assert [r["numerics.method"] for r in rows] == ["reduced"] and rows[0]["status"] == "done"
    assert len(list(cases.glob("*/result.json"))) == 1
    assert not (out / ".lock").exists()
    resumed = _start(tmp_path, "study", study, "-o", out, "--resume", name="resumed")
    _wait_for(lambda: second_case_running(stopped), proc=resumed)  # the full case again
    rc, stdout, err = _stop(resumed, signal.SIGTERM)
    assert rc == 143 and " done in " not in stdout  # the reduced case was not redone


def _below(pids) -> dict:
    """pid -> command line of every process below ``pids``."""
    found, todo = {}, list(pids)
    while todo:
        pid = todo.pop()
        try:
            for task in os.listdir(f"/proc/{pid}/task"):
                with open(f"/proc/{pid}/task/{task}/children") as fh:
                    todo += [int(k) for k in fh.read().split()]
            if pid not in pids:
                with open(f"/proc/{pid}/cmdline", "rb") as fh:
                    found[pid] = fh.read()
        except OSError:
            pass  # ended meanwhile
    return found


@pytest.mark.parametrize("ranks", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_item1_ctrl_c_during_form_compilation_leaves_the_cases_unfinished(tmp_path,
                                                                         monkeypatch, ranks):
    """Ctrl-C while the JIT compiles a case's forms (an empty JIT cache), to every process of
    each rank's group (the compiler too, as a terminal does): the study stops with one line,
    no case is recorded failed, and --resume runs them all."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))  # ffcx's cache: empty
    study = tmp_path / "study.toml"
    study.write_text(STRIP.replace("mesh_size = 0.25", 'mesh_size = 0.25\nmethod = "full"')
                     .replace("[1e-3, 1.0, 10.0]", "[1.0, 10.0]"))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "treadsim", "study", study, "-o", out]
    cmd = [mpiexec(), "-n", "2", *cmd] if ranks > 1 else cmd
    proc = subprocess.Popen(cmd, cwd=ROOT, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:
        pids = [proc.pid] if ranks == 1 else _ranks_of(proc.pid)
        below = _below(pids) if len(pids) == ranks else {}
        if any(b"libffcx_" in line for line in below.values()):  # the JIT's gcc, cc1, as
            break
        time.sleep(0.01)
    assert proc.poll() is None, proc.communicate()[1]

    def send(sig, targets):
        for pid in targets:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, sig)

    send(signal.SIGINT, [*pids, *below])
    try:
        _, err = proc.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        send(signal.SIGKILL, [proc.pid, *pids, *below])
        pytest.fail(f"no stop after SIGINT: {proc.communicate()[1][-2000:]}")
    assert proc.returncode == 130 and own_lines(err) == ["treadsim study: interrupted"], err
    statuses = [json.loads(p.read_text())["status"] for p in out.glob("cases/*/result.json")]
    assert "failed" not in statuses
    resumed = run_cli("study", study, "-o", out, "--resume", ranks=ranks)
    assert resumed.returncode == 0, resumed.stderr
    assert [r["status"] for r in _rows(out / "results.csv")] == ["done", "done"]


# --- item 2: errors under mpiexec end every rank with one line --------------------------------

@pytest.mark.mpi
@pytest.mark.parametrize("where", ["a-file", "a-file/below", "/proc/treadsim-out"])
def test_item2_output_that_cannot_be_made_ends_both_ranks_with_one_line(tmp_path, where):
    (tmp_path / "a-file").write_text("not a folder\n")
    target = where if where.startswith("/") else tmp_path / where
    for command in (["run", SCENES / "block1.toml"], ["study", ROOT / "studies" / "blocks.toml"]):
        r = run_cli(*command, "-o", target, ranks=2, timeout=120)
        assert r.returncode == 2, r.stderr
        lines = own_lines(r.stderr)
        assert len(lines) == 1 and f"-o {target}" in lines[0], r.stderr


# --- item 3: one writer per output folder -----------------------------------------------------

@pytest.mark.slow
def test_item3_second_writer_is_refused(tmp_path):
    out = tmp_path / "out"
    first = _start(tmp_path, "run", SCENES / "block4.toml", *FULL, "-o", out)
    try:
        _wait_for(lambda: _line_count(out / "timeseries.csv") >= 2, proc=first)
        before = (out / "timeseries.csv").read_text()
        second = run_cli("run", SCENES / "block1.toml", "-o", out, "--overwrite")
        assert second.returncode == 2
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and "in use by another treadsim process" in lines[0]
        assert f"pid {first.pid}" in lines[0]
        study = run_cli("study", ROOT / "studies" / "blocks.toml", "-o", out, "--resume")
        assert study.returncode == 2 and "in use by another treadsim process" in study.stderr
        assert (out / "timeseries.csv").read_text().startswith(before)  # not spliced
    finally:
        rc, _, _ = _stop(first)
    assert rc == 130


@pytest.mark.slow
def test_item3_second_study_on_one_folder_is_refused(tmp_path):
    study = tmp_path / "study.toml"  # one case that runs until it is stopped
    study.write_text('metrics = ["final_separation"]\n' + SLOW_BASE +
                     '[[sweep]]\nkey = "numerics.method"\nvalues = ["full"]\n')
    out = tmp_path / "out"
    first = _start(tmp_path, "study", study, "-o", out)
    try:
        _wait_for(lambda: any(_line_count(p) >= 2 for p in out.glob("cases/*/timeseries.csv")),
                  proc=first)
        second = run_cli("study", study, "-o", out, "--resume")
        assert second.returncode == 2, second.stderr
        assert second.stderr.strip().splitlines() == [
            f"treadsim study: error: {out} is in use by another treadsim process (pid "
            f"{first.pid}): wait for it to end, or use another -o"]
    finally:
        rc, _, _ = _stop(first)
    assert rc == 130 and not (out / "results.csv").exists()  # nothing recorded by the second


# --- item 4: no silent overwrite ----------------------------------------------------------------

@pytest.fixture(scope="module")
def strip_scene(tmp_path_factory):
    """A smooth strip that the full method solves in a few seconds."""
    path = tmp_path_factory.mktemp("strip") / "strip.toml"
    path.write_text('[geometry]\nkind = "rectangle"\nlength = "10 mm"\nwidth = "10 mm"\n'
                    'drained_sides = ["x-", "x+"]\n[effects]\nblock = "rigid"\n'
                    '[fluid]\nviscosity = 1.0\n[load]\nnominal_pressure = "0.1 MPa"\n'
                    'initial_separation = "50 um"\n[time]\nend = "10 s"\n'
                    '[numerics]\nmesh_size = 0.5\nmethod = "full"\n')
    return path


def test_item4_run_into_a_non_empty_folder_needs_overwrite(tmp_path, strip_scene):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    r = run_cli("run", strip_scene, "-o", out)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        f"treadsim run: error: {out} is not empty: pass --overwrite to replace it, "
        "or another -o"]
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


@pytest.mark.slow
def test_item4_overwrite_replaces_the_whole_folder_or_nothing(tmp_path, strip_scene):
    out = tmp_path / "out"
    assert run_cli("run", strip_scene, "-o", out).returncode == 0
    old = (out / "summary.json").read_bytes()
    # a run that cannot start (a PETSc option PETSc rejects): the old results stay as they were
    bad = run_cli("run", strip_scene, "-o", out, "--overwrite", "--", "-ksp_type", "bogus")
    assert bad.returncode != 0
    assert (out / "summary.json").read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no partial folder left
    # a run that fails in the solver after its first row: replaces the folder as a whole
    failed = run_cli("run", strip_scene, "-o", out, "--overwrite", "--", "-snes_max_it", "0")
    assert failed.returncode == 3, failed.stderr
    summary = json.loads((out / "summary.json").read_text())
    rows = _rows(out / "timeseries.csv")
    assert summary["status"] == "failed"
    assert float(rows[-1]["time_s"]) == summary["final"]["time_s"]  # one run's files
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def _folder_bytes(folder) -> dict:
    """Relative path -> content of every file under ``folder``."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*")
            if p.is_file()}


def test_item4_overwrite_stopped_by_sigterm_leaves_the_old_results(tmp_path, strip_scene):
    """The old results stay until the new run ends: a SIGTERM that stops it leaves the
    folder as it was, and no partial folder."""
    out = tmp_path / "out"
    assert run_cli("run", strip_scene, "-o", out).returncode == 0
    before = _folder_bytes(out)
    proc = _start(tmp_path, "run", SCENES / "block4.toml", *FULL, "-o", out, "--overwrite")
    partial = tmp_path / f".out.partial-{proc.pid}"
    _wait_for(lambda: _line_count(partial / "timeseries.csv") >= 4, proc=proc)
    rc, _, err = _stop(proc, signal.SIGTERM)
    assert rc == 143 and err.strip().splitlines() == ["treadsim run: interrupted"]
    assert _folder_bytes(out) == before
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_item4_partial_folders_of_killed_runs_are_removed_by_the_next_run(tmp_path,
                                                                           strip_scene):
    """A run killed by SIGKILL leaves its ``.out.partial-PID``; the next run into ``out``
    removes it, keeps those of live processes, and puts back an ``.out.old-PID`` of an ended
    one when ``out`` is gone (a kill during the swap)."""
    out = tmp_path / "out"
    assert run_cli("run", strip_scene, "-o", out).returncode == 0
    proc = _start(tmp_path, "run", SCENES / "block4.toml", *FULL, "-o", out, "--overwrite")
    killed = tmp_path / f".out.partial-{proc.pid}"
    _wait_for(lambda: _line_count(killed / "timeseries.csv") >= 2, proc=proc)
    proc.kill()
    proc.wait(timeout=60)
    live = tmp_path / f".out.partial-{os.getpid()}"
    live.mkdir()
    again = run_cli("run", strip_scene, "-o", out, "--overwrite")
    assert again.returncode == 0, again.stderr
    assert not killed.exists() and live.is_dir()
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"
    # killed between the two renames of the swap: the old results set aside are put back
    before = _folder_bytes(out)
    out.rename(tmp_path / f".out.old-{proc.pid}")
    refused = run_cli("run", strip_scene, "-o", out)
    assert refused.returncode == 2 and "is not empty" in refused.stderr
    assert _folder_bytes(out) == before


@pytest.mark.slow
def test_item4_resume_refuses_a_folder_of_another_study(tmp_path):
    mine, other = tmp_path / "mine.toml", tmp_path / "other.toml"
    mine.write_text(STRIP.replace("[1e-3, 1.0, 10.0]", "[1.0]"))
    other.write_text(STRIP.replace("[1e-3, 1.0, 10.0]", "[10.0]"))
    out = tmp_path / "out"
    assert run_cli("study", mine, "-o", out).returncode == 0
    before = (out / "results.csv").read_bytes()
    r = run_cli("study", other, "-o", out, "--resume")
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        f"treadsim study: error: {out} holds the study {mine.resolve()}, not "
        f"{other.resolve()}: use another -o"]
    assert (out / "results.csv").read_bytes() == before


# --- item 5: damaged case files -------------------------------------------------------------------

@pytest.mark.slow
def test_item5_damaged_case_files_are_redone_with_one_warning_each(tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(STRIP.replace("[1e-3, 1.0, 10.0]", "[1e-3, 1.0, 10.0, 100.0]"))
    out = tmp_path / "out"
    assert run_cli("study", study, "-o", out).returncode == 0
    whole = {r["case_id"]: r for r in _rows(out / "results.csv")}
    a, b, c, d = sorted(whole)
    text = (out / "cases" / a / "result.json").read_text()
    (out / "cases" / a / "result.json").write_text(text[: len(text) // 2])  # truncated
    (out / "cases" / b / "result.json").write_text("{}")
    (out / "cases" / c / "timeseries.csv").write_text("")
    (out / "cases" / d / "result.json").write_text("")
    r = run_cli("study", study, "-o", out, "--resume")
    assert r.returncode == 0, r.stderr
    warnings = r.stderr.strip().splitlines()
    assert len(warnings) == 4 and all(w.startswith("treadsim study: warning: case ")
                                      and w.endswith(": redoing it") for w in warnings), r.stderr
    assert r.stdout.count(" done in ") == 4
    again = {r["case_id"]: r for r in _rows(out / "results.csv")}
    assert set(again) == set(whole)
    for cid, row in whole.items():
        assert again[cid]["final_separation_m"] == row["final_separation_m"]
        assert again[cid]["status"] == "done"


# --- item 11: what a user sees ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def block1_run(tmp_path_factory):
    """Block1 run as a user runs it: (its output folder, the finished process, wall s)."""
    out = tmp_path_factory.mktemp("block1") / "out"
    start = time.perf_counter()
    r = run_cli("run", SCENES / "block1.toml", "-o", out)
    wall = time.perf_counter() - start
    assert r.returncode == 0, r.stderr
    return out, r, wall


def test_item11_run_says_where_the_results_are_with_a_headline(block1_run):
    out, r, _ = block1_run
    lines = r.stdout.strip().splitlines()
    assert lines[0] == f"results: {out}/" and len(lines) == 3
    s = json.loads((out / "summary.json").read_text())
    t10 = s["milestones"]["separation"]["1e-05"]
    assert lines[1].startswith("milestones: ") and f"u = 1e-05 m at {t10:.3g} s" in lines[1]
    assert "u = 2e-06 m not reached" in lines[1]
    eq, final = s["equilibrium"], s["final"]
    assert lines[2] == (f"equilibrium: u = {eq['separation_m']:.3g} m, A/A0 = "
                        f"{eq['contact_area_ratio']:.3g}; at t = {final['time_s']:.3g} s: "
                        f"u = {final['separation_m']:.3g} m, A/A0 = "
                        f"{final['contact_area_ratio']:.3g}")


@pytest.mark.slow
def test_item11_surface_says_where_the_results_are_with_a_headline(tmp_path):
    out = tmp_path / "surface"
    r = run_cli("surface", SCENES / "block1.toml", "-o", out)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[0] == f"results: {out}/" and len(lines) == 3
    with open(out / "closures.csv", newline="") as fh:
        table = [(float(x["separation_m"]), float(x["contact_pressure_pa"]))
                 for x in csv.DictReader(fh)]
    eq = json.loads((out / "summary.json").read_text())["equilibrium"]
    # the equilibrium separation is where the tabulated p_cont crosses p0 = 0.16 MPa
    below = max(u for u, p in table if p >= 1.6e5)
    above = min(u for u, p in table if p <= 1.6e5)
    assert below <= eq["separation_m"] <= above
    assert lines[2].startswith(f"equilibrium at p0 = 1.6e+05 Pa: u = {eq['separation_m']:.3g} m")


def test_item11_version_works_from_the_install():
    import gmsh
    import scipy

    v = run_cli("--version")
    assert v.returncode == 0 and "None" not in v.stdout, v.stdout
    found = dict(line.split(" ", 1) for line in v.stdout.strip().splitlines())
    assert found["dolfinx"].startswith("0.11")
    assert found["gmsh"] == gmsh.__version__ and found["scipy"] == scipy.__version__
    assert found["mumps"][0].isdigit() and found["mpi"]


def test_item11_help_names_default_folders_and_petsc_options():
    for command, folder in (("run", "results/run"), ("study", "results/study"),
                            ("surface", "results/surface"), ("mesh", "results/mesh")):
        h = run_cli(command, "--help")
        assert h.returncode == 0 and f"(default: {folder})" in " ".join(h.stdout.split())
        if command in ("run", "study"):
            assert "PETSc options go after '--'" in " ".join(h.stdout.split())


def test_item11_plan_into_a_closed_pipe_is_quiet():
    r = subprocess.run(f"{sys.executable} -m treadsim plan {SCENES / 'block1.toml'} | head -1",
                       shell=True, capture_output=True, text=True, cwd=ROOT, env=_env(),
                       timeout=120)
    assert r.stdout.startswith("scene: ") and r.stdout.count("\n") == 1
    assert r.stderr == ""


# --- item 17: plan's cost includes the fixed costs ---------------------------------------------------

def test_item17_plan_estimate_includes_set_up_and_compilation():
    """Block1 solves in ~0.01 s: the estimate must be of the whole run (start, closures,
    compilation, meshing, output): over a second (it was 0.011 s), nearly all of it fixed
    costs. Its accuracy, within 2x of measured runs, is tests/test_plan_cost.py."""
    plan = run_cli("plan", SCENES / "block1.toml")
    assert plan.returncode == 0
    cost = plan.stdout.splitlines()[-1]
    seconds = float(cost.split("estimated ")[1].split(" s")[0])
    setup = float(cost.split("set-up ")[1].split(" s")[0])
    output = float(cost.split("output ")[1].split(" s")[0])
    assert seconds > 1.0 and setup + output > 0.9 * seconds


# --- item 12: exit codes and -v / -q ------------------------------------------------------------

@pytest.mark.slow
def test_item12_solver_failure_exits_3_and_bad_input_2(tmp_path, strip_scene):
    failed = run_cli("run", strip_scene, "-o", tmp_path / "a", "--", "-snes_max_it", "0")
    assert failed.returncode == 3
    assert failed.stderr.startswith("treadsim run: error: no time step possible")
    bad = run_cli("run", strip_scene, "-o", tmp_path / "b", "--set", "fluid.viscosity=-1")
    assert bad.returncode == 2 and not (tmp_path / "b").exists()


@pytest.mark.slow
def test_item12_quiet_and_verbose(tmp_path, strip_scene):
    quiet = run_cli("-q", "run", strip_scene, "-o", tmp_path / "q")
    assert quiet.returncode == 0 and quiet.stdout == "" and quiet.stderr == ""
    verbose = run_cli("run", "-v", strip_scene, "-o", tmp_path / "v")
    assert verbose.returncode == 0
    lines = verbose.stdout.splitlines()
    assert lines[0] == f"results: {tmp_path / 'v'}/"
    assert any(line.startswith("wall time: set-up ") for line in lines), verbose.stdout
    assert any(line.startswith("PETSc options: ") and "-snes_type newtonls" in line
               for line in lines), verbose.stdout


# --- item 13: provenance in summary.json --------------------------------------------------------

@pytest.mark.slow
def test_item13_summary_records_how_it_was_made(tmp_path, strip_scene):
    import basix
    import ffcx
    import gmsh
    import scipy
    import ufl

    out = tmp_path / "out"
    r = run_cli("run", strip_scene, "-o", out, "--", "-snes_rtol", "1e-9")
    assert r.returncode == 0, r.stderr
    p = json.loads((out / "summary.json").read_text())["provenance"]
    v = p["versions"]
    assert (v["gmsh"], v["scipy"], v["basix"], v["ufl"], v["ffcx"]) == (
        gmsh.__version__, scipy.__version__, basix.__version__, ufl.__version__,
        ffcx.__version__)
    assert v["mpi"] and v["mumps"][0].isdigit()
    import shutil

    if (ROOT / ".git").exists() and shutil.which("git"):  # a checkout: its commit
        head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"],
                              capture_output=True, text=True, check=True)
        assert p["git"]["commit"] == head.stdout.strip()
    else:  # an installed copy (the docker image has no .git): said so
        assert p["git"] is None
    import datetime

    stamp = datetime.datetime.fromisoformat(p["timestamp"])
    assert abs((datetime.datetime.now(datetime.timezone.utc) - stamp).total_seconds()) < 600
    assert p["host"] == socket.gethostname()
    assert str(strip_scene) in p["command_line"] and "-snes_rtol 1e-9" in p["command_line"]
    assert p["petsc_options"]["solver"]["snes_rtol"] == "1e-9"
    assert p["petsc_options"]["solver"]["pc_factor_mat_solver_type"] == "mumps"
    assert set(p["milestone_units"]) == {"separation", "contact_fraction_of_final",
                                         "contact_fraction_of_equilibrium"}


# --- item 16: study outputs -----------------------------------------------------------------------

@pytest.mark.slow
def test_item16_swept_columns_carry_units_and_labels_keep_their_values(tmp_path):
    study = tmp_path / "study.toml"
    study.write_text('combine = "zip"\n' + STRIP.split("[[sweep]]")[0] +
                     '[[sweep]]\nkey = "fluid.viscosity"\nvalues = ["1 mPa*s", "1.4 Pa*s"]\n'
                     'labels = ["water", "glycerol"]\n'
                     '[[sweep]]\nkey = "load.nominal_pressure"\nvalues = ["0.1 MPa", "0.2 MPa"]\n')
    out = tmp_path / "out"
    r = run_cli("study", study, "-o", out)
    assert r.returncode == 0, r.stderr
    with open(out / "results.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert header[:4] == ["case_id", "fluid.viscosity", "fluid.viscosity [Pa s]",
                          "load.nominal_pressure [Pa]"]
    rows = sorted(_rows(out / "results.csv"), key=lambda r: float(r["fluid.viscosity [Pa s]"]))
    assert [r["fluid.viscosity"] for r in rows] == ["water", "glycerol"]
    assert [float(r["fluid.viscosity [Pa s]"]) for r in rows] == pytest.approx([1e-3, 1.4])
    assert [float(r["load.nominal_pressure [Pa]"]) for r in rows] == pytest.approx([1e5, 2e5])
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == []
    assert "| fluid.viscosity [Pa s] |" in (out / "report.md").read_text()
