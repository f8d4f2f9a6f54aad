"""Studies that run: stopped and resumed, serial against mpiexec -n 2, eq. (10) per case."""

import csv
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import ROOT, _env, run_cli, run_python, viscosity_sweep_study

STUDY = viscosity_sweep_study(["time_to_separation 2 um", "separation_at 1 s", "final_separation"],
                              "VALUES")


def _study(tmp_path, values="{ log = [1e-3, 1e2, 6] }"):
    path = tmp_path / "study.toml"
    path.write_text(STUDY.replace("VALUES", values))
    return path


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The study's rows from one uninterrupted serial run (shared by the tests below)."""
    tmp = tmp_path_factory.mktemp("whole")
    out = tmp / "out"
    r = run_cli("study", _study(tmp), "-o", out)
    assert r.returncode == 0, r.stderr
    return _rows(out)


def _rows(out):
    with open(out / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def _numbers(rows):
    keep = ("case_id", "fluid.viscosity [Pa s]", "time_to_separation_2um_s", "separation_at_1s_m",
            "final_separation_m", "status")
    return sorted(tuple(r[k] for k in keep) for r in rows)


@pytest.mark.slow
def test_cases_match_eq10_and_the_report_is_written(tmp_path):
    out = tmp_path / "out"
    r = run_cli("study", _study(tmp_path, "[1e-3, 1.0]"), "-o", out)
    assert r.returncode == 0, r.stderr
    rows = {r["fluid.viscosity [Pa s]"]: r for r in _rows(out)}
    assert rows["0.001"]["status"] == rows["1.0"]["status"] == "done"
    # eq. (10) for the strip: 1/u^2 - 1/u0^2 = 2 t p0 / (eta w^2), at t = 1 s, eta = 1
    u = (1 / 50e-6**2 + 2 * 1.0 * 1e5 / (1.0 * 0.01**2)) ** -0.5
    assert float(rows["1.0"]["separation_at_1s_m"]) == pytest.approx(u, rel=2e-3)
    t = 1.0 * 0.01**2 / (2 * 1e5) * (1 / 2e-6**2 - 1 / 50e-6**2)  # eq. (10) solved for t
    assert float(rows["1.0"]["time_to_separation_2um_s"]) == pytest.approx(t, rel=3e-3)
    assert (out / "report.md").read_text().count("| ") > 3
    assert (out / "histories.png").stat().st_size > 0
    assert (out / "metric_final_separation_m_vs_fluid_viscosity.png").stat().st_size > 0


@pytest.mark.slow
def test_existing_results_need_resume(tmp_path):
    out = tmp_path / "out"
    assert run_cli("study", _study(tmp_path, "[1.0]"), "-o", out).returncode == 0
    r = run_cli("study", _study(tmp_path, "[1.0]"), "-o", out)
    assert r.returncode == 2 and "--resume" in r.stderr


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
@pytest.mark.slow
def test_stopped_study_resumes_to_the_uninterrupted_results(tmp_path, sig, uninterrupted):
    study = _study(tmp_path)
    stopped = tmp_path / "stopped"
    proc = subprocess.Popen([sys.executable, "-m", "treadsim", "study", str(study), "-o",
                             str(stopped)], cwd=ROOT, env=_env(), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(list(stopped.glob("cases/*/result.json"))) < 2:
        time.sleep(0.05)
    proc.send_signal(sig)
    proc.wait(timeout=60)
    finished = {p: p.stat().st_mtime_ns for p in stopped.glob("cases/*/result.json")}
    assert 2 <= len(finished) < 6, "the study must be stopped mid-run"
    r = run_cli("study", study, "-o", stopped, "--resume")
    assert r.returncode == 0, r.stderr
    rows = _rows(stopped)
    assert len(rows) == 6 and len({r["case_id"] for r in rows}) == 6
    assert _numbers(rows) == _numbers(uninterrupted)
    for p, mtime in finished.items():  # no finished case was computed again
        assert p.stat().st_mtime_ns == mtime
    assert r.stdout.count(" done in ") == 6 - len(finished)


@pytest.mark.mpi
def test_two_ranks_give_the_serial_results(tmp_path, uninterrupted):
    parallel = tmp_path / "parallel"
    r = run_cli("study", _study(tmp_path), "-o", parallel, ranks=2)
    assert r.returncode == 0, r.stderr
    assert _numbers(_rows(parallel)) == _numbers(uninterrupted)
    assert {line.split("group ")[1][0] for line in r.stdout.splitlines() if "group" in line} \
        == {"0", "1"}, "both ranks must take cases"
    assert os.path.exists(parallel / "report.md")


NO_FILE_LOCKS = """
import fcntl, os, sys
from pathlib import Path

folder = Path(sys.argv[1]).resolve()
real = fcntl.flock


def guarded(fd, operation):
    path = Path(os.readlink(f"/proc/self/fd/{fd if isinstance(fd, int) else fd.fileno()}"))
    if folder in path.parents and path != folder / ".lock":
        raise AssertionError(f"a file lock on {path}")
    return real(fd, operation)


fcntl.flock = guarded
fcntl.lockf = lambda *a: (_ for _ in ()).throw(AssertionError("lockf"))
from treadsim.cli import main

sys.exit(main(sys.argv[2:]))
"""
"""``treadsim ARGS`` with every file lock in the output folder (argv[1]) but the folder's own
``.lock`` made an error."""


@pytest.mark.mpi
def test_a_long_case_does_not_hold_up_the_other_group(tmp_path):
    """The dispatch: while one group runs the long case, the other takes the three short ones,
    with no file lock (and no counter file) in the study's folder."""
    study = tmp_path / "study.toml"
    study.write_text(STUDY.replace("VALUES", "[0.1, 1.0, 0.9, 0.8]")
                     .replace('key = "fluid.viscosity"', 'key = "numerics.mesh_size"')
                     .replace("mesh_size = 0.25", 'method = "full"'))
    script = tmp_path / "no_locks.py"
    script.write_text(NO_FILE_LOCKS)
    out = tmp_path / "out"
    r = run_python(script, out, "study", study, "-o", out, ranks=2)
    assert r.returncode == 0, r.stderr
    groups, walls = {}, {}
    for line in r.stdout.splitlines():
        if " done in " in line:
            group = line.split("group ")[1][0]
            groups.setdefault(group, []).append(line.split("mesh_size=")[1])
            walls[group] = walls.get(group, 0.0) + float(line.split(" done in ")[1].split()[0])
    long_group = next(g for g, sizes in groups.items() if "0.1" in sizes)
    assert groups[long_group] == ["0.1"], groups
    assert sorted(sum(groups.values(), [])) == ["0.1", "0.8", "0.9", "1.0"]
    assert len(_rows(out)) == 4 and sorted(p.name for p in out.iterdir()
                                           if p.name.startswith(".")) == []


@pytest.mark.slow
def test_list_prints_the_case_ids_in_the_study_order(tmp_path, uninterrupted):
    listed = run_cli("study", _study(tmp_path), "--list", "-o", tmp_path / "listed")
    assert listed.returncode == 0 and not (tmp_path / "listed").exists(), listed.stderr
    ids = listed.stdout.split()
    assert ids == [r["case_id"] for r in uninterrupted]  # results.csv keeps the study's order
    shard = run_cli("study", _study(tmp_path), "--list", "--shard", "2/4")
    assert shard.stdout.split() == ids[1::4]
    picked = run_cli("study", _study(tmp_path), "--list", "--case", f"{ids[4]},{ids[0]}")
    assert picked.stdout.split() == [ids[0], ids[4]]


@pytest.mark.slow
def test_shards_in_two_processes_then_merge_give_the_serial_results(tmp_path, uninterrupted):
    study, out = _study(tmp_path), tmp_path / "shared"
    shards = [subprocess.Popen([sys.executable, "-m", "treadsim", "study", str(study),
                                "--shard", f"{i}/2", "-o", str(out)], cwd=ROOT, env=_env(),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
              for i in (1, 2)]
    ran = []
    for proc in shards:
        stdout, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stderr
        ran.append(stdout.count(" done in "))
    assert ran == [3, 3]  # the shards split the six cases, no case twice
    assert not (out / "results.csv").exists()  # a shard leaves results.csv to --merge
    merged = run_cli("study", study, "-o", out, "--merge")
    assert merged.returncode == 0 and merged.stderr == "", merged.stderr
    assert _numbers(_rows(out)) == _numbers(uninterrupted)
    assert [r["case_id"] for r in _rows(out)] == [r["case_id"] for r in uninterrupted]
    assert sorted(p.name for p in out.rglob(".*")) == []  # no partial folder, no lock left
    assert (out / "report.md").read_text().count("| done |") == 6


@pytest.mark.slow
def test_merge_lists_the_missing_cases(tmp_path, uninterrupted):
    study, out = _study(tmp_path), tmp_path / "out"
    first, second = uninterrupted[0]["case_id"], uninterrupted[3]["case_id"]
    r = run_cli("study", study, "-o", out, "--case", first, "--case", second)
    assert r.returncode == 0 and r.stdout.count(" done in ") == 2, r.stderr
    again = run_cli("study", study, "-o", out, "--case", first)  # finished: not run again
    assert again.returncode == 0 and " done in " not in again.stdout, again.stderr
    merged = run_cli("study", study, "-o", out, "--merge")
    assert merged.returncode == 0, merged.stderr
    warnings = merged.stderr.strip().splitlines()
    missing = [row["case_id"] for row in uninterrupted if row["case_id"] not in (first, second)]
    assert warnings == [f"treadsim study: warning: case {cid} missing (unfinished): "
                        f"fluid.viscosity={row['fluid.viscosity [Pa s]']}"
                        for cid, row in zip(missing, [row for row in uninterrupted
                                                      if row["case_id"] in missing])]
    assert _numbers(_rows(out)) == sorted(n for n in _numbers(uninterrupted)
                                          if n[0] in (first, second))
    report = (out / "report.md").read_text()
    assert "2 of 6 cases finished" in report and all(f"`{cid}`" in report for cid in missing)


@pytest.mark.parametrize("args, words", [
    (["--shard", "3/2"], "--shard = '3/2': must be I/N with integers 1 <= I <= N"),
    (["--shard", "0/2"], "--shard = '0/2': must be I/N with integers 1 <= I <= N"),
    (["--shard", "one/two"], "--shard = 'one/two': must be I/N"),
    (["--case", "0123456789ab"], "--case = '0123456789ab': not a case of"),
    (["--case", "x", "--shard", "1/2"], "give --case or --shard, not both"),
    (["--merge", "--shard", "1/2"], "--merge = True: assembles every finished case"),
])
def test_bad_selection_is_one_line_and_writes_nothing(tmp_path, args, words):
    out = tmp_path / "out"
    r = run_cli("study", _study(tmp_path), "-o", out, *args)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("treadsim study: error: ") \
        and words in lines[0], r.stderr
    assert not out.exists()


@pytest.mark.slow
def test_a_metric_added_later_is_filled_on_resume_without_solving(tmp_path):
    study = _study(tmp_path, "[1.0]")
    out = tmp_path / "out"
    assert run_cli("study", study, "-o", out).returncode == 0
    study.write_text(study.read_text().replace('"final_separation"]',
                                               '"final_separation", "separation_at 10 s"]'))
    r = run_cli("study", study, "-o", out, "--resume")
    assert r.returncode == 0, r.stderr
    assert " done in " not in r.stdout  # nothing solved again
    # eq. (10) for the strip at t = 10 s, eta = 1 Pa s
    u = (1 / 50e-6**2 + 2 * 10.0 * 1e5 / (1.0 * 0.01**2)) ** -0.5
    assert float(_rows(out)[0]["separation_at_10s_m"]) == pytest.approx(u, rel=2e-3)


def test_a_study_from_python_with_an_override_of_its_base_matches_eq10(tmp_path):
    """``treadsim.study(treadsim.load_study(path, ["load.nominal_pressure=2e5"]), out)``: the
    rows of results.csv as dicts, at the overridden load (eq. (10) at p0 = 0.2 MPa)."""
    import treadsim

    spec = treadsim.load_study(_study(tmp_path, "[1.0]"), ["load.nominal_pressure=2e5"])
    rows = treadsim.study(spec, tmp_path / "out")
    assert [r["status"] for r in rows] == ["done"]
    u = (1 / 50e-6**2 + 2 * 1.0 * 2e5 / (1.0 * 0.01**2)) ** -0.5
    assert rows[0]["separation_at_1s_m"] == pytest.approx(u, rel=2e-3)
    assert rows[0]["fluid.viscosity [Pa s]"] == 1.0


@pytest.mark.slow
def test_study_set_overrides_the_base_from_the_command_line(tmp_path):
    out = tmp_path / "out"
    r = run_cli("study", _study(tmp_path, "[1.0]"), "--set", "load.nominal_pressure=2e5",
                "-o", out)
    assert r.returncode == 0, r.stderr
    u = (1 / 50e-6**2 + 2 * 1.0 * 2e5 / (1.0 * 0.01**2)) ** -0.5
    assert float(_rows(out)[0]["separation_at_1s_m"]) == pytest.approx(u, rel=2e-3)
    bad = run_cli("study", _study(tmp_path, "[1.0]"), "--set", "load.nominal_pressure=-1",
                  "-o", tmp_path / "bad")
    assert bad.returncode == 2 and "load.nominal_pressure" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1


def test_a_minimal_study_writes_each_case_s_table_and_summary_only(tmp_path):
    import treadsim

    rows = treadsim.study(treadsim.load_study(_study(tmp_path, "[1.0]")), tmp_path / "out",
                          outputs="minimal")
    assert [r["status"] for r in rows] == ["done"]
    case = tmp_path / "out" / "cases" / rows[0]["case_id"]
    assert sorted(p.name for p in case.iterdir()) == ["result.json", "summary.json",
                                                      "timeseries.csv"]
