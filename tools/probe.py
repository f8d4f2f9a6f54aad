#!/usr/bin/env python3
"""Robustness probes of treadsim's command line: sliding, study, cache and checkpoint.

Each probe is a command line (or a short sequence: start, signal, resume) and what it must
give under treadsim's contract for bad input and interruptions:

- the exit code is in the probe's allowed set (0 done, 2 bad input, 3 solver cannot go on,
  130/143 stopped by SIGINT/SIGTERM; 1, an internal error, is never allowed);
- a failing command writes ONE line on stderr; a stop's line is ``treadsim CMD: interrupted``;
- no ``Traceback`` on stderr; the command ends within the probe's timeout (no hang);
- no NaN in a result written (timeseries.csv, results.csv, summary.json);
- a stop keeps the finished rows; a resume gives the rows of a run left alone (where cheap);
- a refused command leaves what was in the folder as it was.

    python tools/probe.py                 # every probe, a table, totals; exit 1 on any FAIL
    python tools/probe.py --only S01 K02  # some of them (a fixture they need runs too)
    python tools/probe.py --list          # ids and descriptions

The treadsim command is ``$TREADSIM_BIN``, else ``.venv/bin/treadsim`` of this checkout, else
the one on PATH. Every command runs under ``nice -n 5`` with the mesh and closure caches in a
temporary folder (``--keep`` keeps it and prints where it is).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

REPO = Path(__file__).resolve().parent.parent
SCENES = REPO / "studies" / "scenes"
P1 = str(SCENES / "protocol_block1.toml")          # the sliding protocol, Block1 (rigid)
P4 = str(SCENES / "protocol_block4.toml")
TILTED = str(SCENES / "block1_tilted_sliding.toml")
GROOVES = str(SCENES / "grooves3.toml")
B1 = str(SCENES / "block1.toml")

COARSE = ["--set", "numerics.mesh_size=4"]
SHORT = ["--set", "time.end=12s"]                   # 2 s of sliding after the 10 s wait
FAST = COARSE + SHORT
# A time-stepped run long enough to be stopped mid-way (~10-20 s on a loaded 2-core machine):
# the compliant layer, a fine time tolerance, a checkpoint at each output time.
SLOW = ["--set", "numerics.mesh_size=1", "--set", "effects.block=compliant",
        "--set", "numerics.time_tolerance=1e-6",
        "--set", 'time.outputs=["1 s","20 s","40 s"]']

ALLOWED_NOTE = {0: "done", 2: "bad input", 3: "solver", 130: "SIGINT", 143: "SIGTERM"}


# --- running one command ------------------------------------------------------------------------

@dataclass
class Res:
    argv: list
    rc: int | None
    out: str
    err: str
    secs: float
    timed_out: bool = False

    @property
    def last(self) -> str:
        lines = [x for x in self.err.strip().splitlines() if x.strip()]
        return lines[-1] if lines else ""

    @property
    def err_lines(self) -> list[str]:
        return [x for x in self.err.strip().splitlines() if x.strip()]


class Ctx:
    """What the probes share: the treadsim command, the temporary root, the environment, the
    fixtures made once (a reference run, a stopped run, a finished study)."""

    def __init__(self, root: Path, bin_: str):
        self.root = root
        self.bin = bin_
        self.env = dict(os.environ)
        self.env["TREADSIM_CACHE"] = str(root / "cache")
        self.env.pop("TREADSIM_MESH_CACHE", None)
        self.env.setdefault("OMP_NUM_THREADS", "1")
        self._fixtures: dict = {}

    def dir(self, name: str) -> Path:
        p = self.root / "p" / name
        p.mkdir(parents=True, exist_ok=True)
        return p

    def cmd(self, args: list) -> list:
        return ["nice", "-n", "5", self.bin] + [str(a) for a in args]

    def popen(self, args: list, env: dict | None = None, cwd=None) -> subprocess.Popen:
        e = dict(self.env)
        e.update(env or {})
        return subprocess.Popen(self.cmd(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, env=e, cwd=cwd or self.root, start_new_session=True)

    def run(self, args: list, timeout: float = 60, env: dict | None = None, cwd=None) -> Res:
        t0 = time.monotonic()
        p = self.popen(args, env, cwd)
        return finish(p, args, timeout, t0)

    def fixture(self, name: str, make: Callable):
        if name not in self._fixtures:
            self._fixtures[name] = make(self)
        return self._fixtures[name]


def finish(p: subprocess.Popen, args, timeout: float, t0: float) -> Res:
    try:
        out, err = p.communicate(timeout=max(0.1, timeout - (time.monotonic() - t0)))
        return Res(list(args), p.returncode, out, err, time.monotonic() - t0)
    except subprocess.TimeoutExpired:
        kill_group(p)
        out, err = p.communicate()
        return Res(list(args), None, out, err, time.monotonic() - t0, timed_out=True)


def kill_group(p: subprocess.Popen) -> None:
    """Ends the process group this script started for ``p`` (its own session)."""
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def wait_for(cond: Callable[[], bool], p: subprocess.Popen, deadline: float) -> bool:
    """Polls ``cond`` until it holds (True), the process ends or the deadline passes (False)."""
    while time.monotonic() < deadline:
        if cond():
            return True
        if p.poll() is not None:
            return cond()
        time.sleep(0.05)
    return False


# --- checks -------------------------------------------------------------------------------------

def contract(res: Res, expect: set, command: str | None = None) -> list[str]:
    """The problems of one command's ending against the contract."""
    bad = []
    if res.timed_out:
        return [f"no end within {res.secs:.0f} s (killed)"]
    if "Traceback" in res.err:
        bad.append("Traceback on stderr")
    if res.rc not in expect:
        bad.append(f"exit {res.rc} not in {sorted(expect)}")
    if res.rc not in (0, None):
        n = len(res.err_lines)
        if n != 1:
            bad.append(f"{n} stderr lines on failure")
    if res.rc in (130, 143) and not res.last.endswith(": interrupted"):
        bad.append("no 'interrupted' line")
    return bad


NAN = re.compile(r"(?i)(?<![a-z])(nan|-?inf|infinity)(?![a-z])")


def nan_in(folder: Path) -> list[str]:
    """Files of a result folder that hold a NaN or an infinity as a value."""
    found = []
    for name in ("timeseries.csv", "results.csv", "summary.json", "result.json"):
        for f in folder.rglob(name):
            if f.is_file():
                text = f.read_text(errors="replace")
                if name.endswith(".json"):
                    if re.search(r"(?<![A-Za-z\"])(NaN|-?Infinity)(?![A-Za-z\"])", text):
                        found.append(str(f.relative_to(folder)))
                else:
                    for row in csv.reader(text.splitlines()):
                        if any(NAN.fullmatch(c.strip()) for c in row):
                            found.append(str(f.relative_to(folder)))
                            break
    return found


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return (rows[0], rows[1:]) if rows else ([], [])


def same_rows(a: Path, b: Path, rtol: float = 1e-7, skip=("wall",)) -> str | None:
    """None when two CSV files hold the same rows (numbers to ``rtol``), else what differs."""
    ha, ra = read_csv(a)
    hb, rb = read_csv(b)
    if ha != hb:
        return f"columns differ ({len(ha)} vs {len(hb)})"
    if len(ra) != len(rb):
        return f"{len(ra)} rows vs {len(rb)} of the run left alone"
    for i, (x, y) in enumerate(zip(ra, rb)):
        for h, u, v in zip(ha, x, y):
            if any(s in h for s in skip):
                continue
            if u == v:
                continue
            try:
                fu, fv = float(u), float(v)
            except ValueError:
                return f"row {i + 1} {h}: {u!r} vs {v!r}"
            if not math.isclose(fu, fv, rel_tol=rtol, abs_tol=1e-300):
                return f"row {i + 1} {h}: {u} vs {v}"
    return None


def snapshot(folder: Path) -> dict:
    """path -> (size, mtime_ns) of every file under ``folder``."""
    if not folder.exists():
        return {}
    return {str(f.relative_to(folder)): (f.stat().st_size, f.stat().st_mtime_ns)
            for f in folder.rglob("*") if f.is_file()}


# --- the probe table ----------------------------------------------------------------------------

@dataclass
class Probe:
    id: str
    desc: str
    expect: set
    args: list | None = None          # a plain command (treadsim ARGS), or
    seq: Callable | None = None       # a sequence: seq(ctx, probe) -> (Res, [problems])
    timeout: float = 60
    setup: Callable | None = None     # setup(ctx, dir) before the command (files, folders)
    check: Callable | None = None     # check(ctx, dir, res) -> [problems] after it
    env: dict = field(default_factory=dict)
    shown: str = ""                   # the command as a shell line (for a failure's report)
    note: str = ""                    # what else a failure's report shows (a study file's text)

    def expected(self) -> str:
        return "/".join(str(c) for c in sorted(self.expect))


def out(d: Path) -> list:
    return ["-o", str(d / "out")]


def run_scene(scene, *sets, base=FAST, extra=()) -> Callable:
    """``run SCENE -o DIR/out --overwrite BASE --set ...``; sets are KEY=VALUE strings."""
    def args(d: Path) -> list:
        a = ["run", scene, "-o", str(d / "out"), "--overwrite", *base]
        for s in sets:
            a += ["--set", s]
        return a + list(extra)
    return args


def plan_scene(scene, *sets, base=COARSE) -> Callable:
    def args(d: Path) -> list:
        a = ["plan", scene, *base]
        for s in sets:
            a += ["--set", s]
        return a
    return args


def no_nan(ctx, d, res):
    return [f"NaN/inf written in {f}" for f in nan_in(d)]


def nothing_written(ctx, d, res):
    o = d / "out"
    if res.rc not in (0,) and o.exists() and any(o.iterdir()):
        return [f"a refused command wrote into {o}"]
    return []


def both(*checks):
    def c(ctx, d, res):
        bad = []
        for f in checks:
            bad += f(ctx, d, res)
        return bad
    return c


def bad_set(pid, desc, scene, *sets, expect=frozenset({2}), plan=False, timeout=60):
    """A probe of a bad or odd ``--set``: a run (or plan) that must refuse with one line."""
    a = plan_scene(scene, *sets) if plan else run_scene(scene, *sets)
    return Probe(pid, desc, set(expect), args=a, timeout=timeout,
                 check=both(no_nan, nothing_written))


def ok_set(pid, desc, scene, *sets, expect=frozenset({0}), timeout=90, base=FAST):
    """A valid (or borderline) scene that must run, or refuse / stop cleanly as allowed."""
    return Probe(pid, desc, set(expect), args=run_scene(scene, *sets, base=base),
                 timeout=timeout, check=no_nan)


# --- fixtures: made once, shared by the probes that need them -----------------------------------

def _reference(ctx: Ctx) -> Path:
    """The SLOW scene run left alone: the rows a resumed run must give."""
    d = ctx.dir("_reference")
    res = ctx.run(["run", P1, "-o", d / "out", "--overwrite", *SLOW], timeout=240)
    if res.rc != 0:
        raise RuntimeError(f"reference run failed: exit {res.rc}: {res.last}")
    return d / "out"


def complete_checkpoints(folder: Path) -> list[Path]:
    cp = folder / "checkpoint"
    if not cp.is_dir():
        return []
    return sorted(p for p in cp.iterdir() if p.name.isdigit() and (p / "complete.json").exists())


def stop_run(ctx: Ctx, d: Path, sig=signal.SIGTERM, wait_checkpoints: int = 1,
             args=None, timeout: float = 240) -> tuple[Res, bool]:
    """Starts the SLOW run into ``d/out``, signals it once ``wait_checkpoints`` checkpoints are
    complete; (its result, whether the signal came before it ended)."""
    o = d / "out"
    args = args or ["run", P1, "-o", o, "--overwrite", *SLOW]
    t0 = time.monotonic()
    p = ctx.popen(args)
    hit = wait_for(lambda: len(complete_checkpoints(o)) >= wait_checkpoints, p, t0 + timeout - 30)
    sent = False
    if hit and p.poll() is None:
        time.sleep(0.2)
        p.send_signal(sig)
        sent = True
    return finish(p, args, timeout, t0), sent


def _stopped(ctx: Ctx) -> Path:
    """A SLOW run stopped by SIGTERM after its first checkpoint (a template: copied, not used)."""
    d = ctx.dir("_stopped")
    res, sent = stop_run(ctx, d)
    if not sent or res.rc != 143:
        raise RuntimeError(f"could not make a stopped run: signal sent {sent}, exit {res.rc}: "
                           f"{res.last}")
    return d / "out"


def copy_stopped(ctx: Ctx, d: Path) -> Path:
    src = ctx.fixture("stopped", _stopped)
    dst = d / "out"
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst)
    return dst


STUDY_METRICS = '["break_loose_friction", "final_contact", "final_separation"]'


def study_text(values="[1.0, 1.4, 2.0]", key="fluid.viscosity", extra="", base_extra="",
               scene=P1, mesh=4.0, end="12 s", head="", sweep_extra="", block="rigid") -> str:
    return f"""{head}title = "probe study"
metrics = {STUDY_METRICS}
{extra}
[base]
from = "{scene}"
numerics = {{ mesh_size = {mesh} }}
time = {{ end = "{end}" }}
effects = {{ block = "{block}" }}
{base_extra}
[[sweep]]
key = "{key}"
values = {values}
{sweep_extra}"""


def write_study(d: Path, text: str, name="study.toml") -> str:
    f = d / name
    f.write_text(text)
    return str(f)


def _study_done(ctx: Ctx) -> Path:
    """The small study (3 rigid sliding cases) run whole: the reference of the study probes."""
    d = ctx.dir("_study")
    s = write_study(d, study_text())
    res = ctx.run(["study", s, "-o", d / "out"], timeout=240)
    if res.rc != 0:
        raise RuntimeError(f"reference study failed: exit {res.rc}: {res.last}")
    return d / "out"


# slow study cases: compliant layer, so a signal can land between (or in) cases
SLOW_STUDY = dict(values="[1.0, 1.4, 2.0, 3.0]", mesh=2.0, end="30 s", block="compliant")


def _slow_study_done(ctx: Ctx) -> Path:
    d = ctx.dir("_slow_study")
    s = write_study(d, study_text(**SLOW_STUDY))
    res = ctx.run(["study", s, "-o", d / "out"], timeout=400)
    if res.rc != 0:
        raise RuntimeError(f"reference slow study failed: exit {res.rc}: {res.last}")
    return d / "out"


def finished_cases(folder: Path) -> list[Path]:
    c = folder / "cases"
    if not c.is_dir():
        return []
    return sorted(p for p in c.iterdir() if not p.name.startswith(".") and (p / "result.json").exists())


# --- sequences ----------------------------------------------------------------------------------

def seq_stop_resume(sig):
    def s(ctx: Ctx, pr: Probe, d: Path):
        ref = ctx.fixture("reference", _reference)
        res, sent = stop_run(ctx, d, sig)
        bad = [] if sent else ["the run ended before the signal (too fast to probe)"]
        code = 143 if sig == signal.SIGTERM else 130
        bad += [f"stop: {b}" for b in contract(res, {code})]
        o = d / "out"
        rows = len(read_csv(o / "timeseries.csv")[1]) if (o / "timeseries.csv").exists() else 0
        if not complete_checkpoints(o):
            bad.append("stop: no complete checkpoint kept")
        r2 = ctx.run(["run", "--resume", o], timeout=240)
        bad += [f"resume: {b}" for b in contract(r2, {0})]
        if r2.rc == 0:
            diff = same_rows(o / "timeseries.csv", ref / "timeseries.csv")
            if diff:
                bad.append(f"resume != run left alone: {diff}")
            bad += [f"NaN in {f}" for f in nan_in(o)]
            if (o / "checkpoint").exists():
                bad.append("checkpoint/ left after the finished resume")
        pr.shown = (f"treadsim run {P1} -o {o} --overwrite {' '.join(SLOW)} & (kill -{sig.name} "
                    f"after {o}/checkpoint/*/complete.json) ; treadsim run --resume {o}")
        r2.err = f"[stop: exit {res.rc}, {rows} rows kept; {res.last}] " + r2.err
        return r2, bad
    return s


def seq_resume_copy(mutate: Callable | None, expect: set, compare=True, extra=(), desc_cmd=""):
    """Resume a copy of the stopped run after ``mutate(folder)``."""
    def s(ctx: Ctx, pr: Probe, d: Path):
        o = copy_stopped(ctx, d)
        note = mutate(o) if mutate else None
        r = ctx.run(["run", "--resume", o, *extra], timeout=240)
        bad = contract(r, expect)
        if r.rc == 0:
            bad += [f"NaN in {f}" for f in nan_in(o)]
            if compare:
                ref = ctx.fixture("reference", _reference)
                diff = same_rows(o / "timeseries.csv", ref / "timeseries.csv")
                if diff:
                    bad.append(f"resume != run left alone: {diff}")
        pr.shown = f"(a SIGTERM-stopped run in {o}{'; ' + note if note else ''}) treadsim run --resume {o} {' '.join(map(str, extra))}"
        return r, bad
    return s


def cp_files(o: Path, which: int = -1) -> list[Path]:
    cps = complete_checkpoints(o)
    return sorted(cps[which].glob("*")) if cps else []


def truncate_last_rank(o: Path) -> str:
    cps = complete_checkpoints(o)
    f = cps[-1] / "rank-0.npz"
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 3])
    return f"truncated {f.relative_to(o)} (of {len(cps)} checkpoints)"


def truncate_all(o: Path) -> str:
    for cp in complete_checkpoints(o):
        for f in cp.glob("rank-*.npz"):
            f.write_bytes(b"")
    return "emptied every checkpoint/*/rank-*.npz"


def garbage_complete(o: Path) -> str:
    cps = complete_checkpoints(o)
    (cps[-1] / "complete.json").write_text("{not json")
    return f"garbage in {cps[-1].relative_to(o)}/complete.json"


def empty_complete_all(o: Path) -> str:
    for cp in complete_checkpoints(o):
        (cp / "complete.json").write_text("{}")
    return "every complete.json = {}"


def remove_checkpoints(o: Path) -> str:
    shutil.rmtree(o / "checkpoint")
    return "removed checkpoint/"


def remove_timeseries(o: Path) -> str:
    (o / "timeseries.csv").unlink(missing_ok=True)
    return "removed timeseries.csv"


def swap_npz_for_random(o: Path) -> str:
    cps = complete_checkpoints(o)
    f = cps[-1] / "rank-0.npz"
    f.write_bytes(os.urandom(max(64, f.stat().st_size)))
    return f"random bytes in {f.relative_to(o)}"


def remove_last_complete(o: Path) -> str:
    cps = complete_checkpoints(o)
    (cps[-1] / "complete.json").unlink()
    return f"removed {cps[-1].relative_to(o)}/complete.json"


def seq_resume_finished(ctx: Ctx, pr: Probe, d: Path):
    ref = ctx.fixture("reference", _reference)
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    shutil.copytree(ref, o)
    before = snapshot(o)
    r = ctx.run(["run", "--resume", o], timeout=60)
    bad = contract(r, {2})
    if snapshot(o) != before:
        bad.append("the finished run's folder was changed")
    pr.shown = f"treadsim run --resume {o}   # {o} holds a finished run"
    return r, bad


def seq_resume_twice(ctx: Ctx, pr: Probe, d: Path):
    """Two resumes of one stopped folder at once: one goes on, the other is refused (lock)."""
    o = copy_stopped(ctx, d)
    t0 = time.monotonic()
    a = ctx.popen(["run", "--resume", o])
    time.sleep(1.5)
    b = ctx.popen(["run", "--resume", o])
    rb = finish(b, ["run", "--resume", o], 240, t0)
    ra = finish(a, ["run", "--resume", o], 240, t0)
    bad = [f"first: {x}" for x in contract(ra, {0, 2})] + [f"second: {x}" for x in contract(rb, {0, 2})]
    if sorted([ra.rc, rb.rc]) != [0, 2]:
        bad.append(f"exits {ra.rc}, {rb.rc}: want one 0 and one 2 (the lock)")
    ref = ctx.fixture("reference", _reference)
    if (o / "timeseries.csv").exists():
        diff = same_rows(o / "timeseries.csv", ref / "timeseries.csv")
        if diff:
            bad.append(f"result != run left alone: {diff}")
    pr.shown = f"treadsim run --resume {o} & sleep 1.5; treadsim run --resume {o}"
    rb.err = f"[first: exit {ra.rc}] " + rb.err
    return rb, bad


def seq_stop_twice(ctx: Ctx, pr: Probe, d: Path):
    """Stop, resume, stop the resume, resume again: the rows of the run left alone."""
    ref = ctx.fixture("reference", _reference)
    o = copy_stopped(ctx, d)
    n0 = len(complete_checkpoints(o))
    t0 = time.monotonic()
    args = ["run", "--resume", o]
    p = ctx.popen(args)
    names0 = {c.name for c in complete_checkpoints(o)}
    hit = wait_for(lambda: bool({c.name for c in complete_checkpoints(o)} - names0), p, t0 + 200)
    sent = False
    if hit and p.poll() is None:
        time.sleep(0.2)
        p.send_signal(signal.SIGTERM)
        sent = True
    r1 = finish(p, args, 240, t0)
    bad = [] if sent else [f"the resume ended before the second signal (checkpoints {n0})"]
    bad += [f"second stop: {b}" for b in contract(r1, {143} if sent else {0})]
    r2 = ctx.run(args, timeout=240)
    bad += [f"second resume: {b}" for b in contract(r2, {0})]
    if r2.rc == 0:
        diff = same_rows(o / "timeseries.csv", ref / "timeseries.csv")
        if diff:
            bad.append(f"resume != run left alone: {diff}")
    pr.shown = (f"(stopped run in {o}) treadsim run --resume {o} & (SIGTERM after a new "
                f"checkpoint); treadsim run --resume {o}")
    r2.err = f"[second stop: exit {r1.rc}: {r1.last}] " + r2.err
    return r2, bad


def seq_double_signal(ctx: Ctx, pr: Probe, d: Path):
    """Two SIGTERMs in a row: the second ends the process at once; no traceback, rows kept."""
    o = d / "out"
    args = ["run", P1, "-o", o, "--overwrite", *SLOW]
    t0 = time.monotonic()
    p = ctx.popen(args)
    hit = wait_for(lambda: len(complete_checkpoints(o)) >= 1, p, t0 + 200)
    if hit and p.poll() is None:
        p.send_signal(signal.SIGTERM)
        time.sleep(0.05)
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    r = finish(p, args, 240, t0)
    bad = [] if hit else ["run ended before the signal"]
    if r.timed_out:
        bad.append("no end (killed)")
    if "Traceback" in r.err:
        bad.append("Traceback on stderr")
    if r.rc not in (143, -15, 130):
        bad.append(f"exit {r.rc} not 143 (or killed by the signal)")
    if complete_checkpoints(o):
        r2 = ctx.run(["run", "--resume", o], timeout=240)
        bad += [f"resume: {b}" for b in contract(r2, {0})]
        r.err += f" [resume: exit {r2.rc}: {r2.last}]"
    else:
        bad.append("no complete checkpoint left")
    pr.shown = f"treadsim run {P1} -o {o} --overwrite {' '.join(SLOW)}; kill -TERM twice after the first checkpoint"
    return r, bad


def seq_early_signal(sig, delay):
    def s(ctx: Ctx, pr: Probe, d: Path):
        o = d / "out"
        args = ["run", P1, "-o", o, "--overwrite", *SLOW]
        t0 = time.monotonic()
        p = ctx.popen(args)
        time.sleep(delay)
        if p.poll() is None:
            p.send_signal(sig)
        r = finish(p, args, 120, t0)
        code = 143 if sig == signal.SIGTERM else 130
        bad = contract(r, {code})
        pr.shown = f"treadsim run {P1} -o {o} --overwrite {' '.join(SLOW)} & sleep {delay}; kill -{sig.name} $!"
        return r, bad
    return s


def seq_overwrite_stopped(ctx: Ctx, pr: Probe, d: Path):
    """A ``run --overwrite`` into a finished run's folder, stopped: the old results stay."""
    o = d / "out"
    r0 = ctx.run(["run", P1, "-o", o, "--overwrite", *FAST], timeout=90)
    bad = [f"first run: {b}" for b in contract(r0, {0})]
    old = (o / "timeseries.csv").read_bytes() if (o / "timeseries.csv").exists() else None
    args = ["run", P1, "-o", o, "--overwrite", *SLOW]
    t0 = time.monotonic()
    p = ctx.popen(args)
    time.sleep(2)  # within its start-up or its first steps (an idle machine ran it in 6 s)
    if p.poll() is None:
        p.send_signal(signal.SIGTERM)
    r = finish(p, args, 240, t0)
    bad += contract(r, {143})
    new = (o / "timeseries.csv").read_bytes() if (o / "timeseries.csv").exists() else None
    if old is None or new != old:
        bad.append("the old results were not kept")
    pr.shown = (f"treadsim run {P1} -o {o} {' '.join(FAST)}; treadsim run {P1} -o {o} --overwrite "
                f"{' '.join(SLOW)} & sleep 2; kill -TERM $!")
    return r, bad


def seq_two_runs(ctx: Ctx, pr: Probe, d: Path):
    """Two runs at once into one folder: one runs, the other is refused with one line."""
    o = d / "out"
    a_args = ["run", P1, "-o", o, "--overwrite", *SLOW]
    b_args = ["run", P1, "-o", o, "--overwrite", *FAST]
    t0 = time.monotonic()
    a = ctx.popen(a_args)
    wait_for(lambda: (o / ".lock").exists() or (o / "checkpoint").exists(), a, t0 + 60)
    b = ctx.popen(b_args)
    rb = finish(b, b_args, 120, t0)
    ra = finish(a, a_args, 240, t0)
    bad = [f"first: {x}" for x in contract(ra, {0})] + [f"second: {x}" for x in contract(rb, {2})]
    if ra.rc == 0 and (o / "summary.json").exists():
        ref = ctx.fixture("reference", _reference)
        diff = same_rows(o / "timeseries.csv", ref / "timeseries.csv")
        if diff:
            bad.append(f"first run's rows changed: {diff}")
    pr.shown = f"treadsim run {P1} -o {o} --overwrite {' '.join(SLOW)} & treadsim run {P1} -o {o} --overwrite {' '.join(FAST)}"
    rb.err = f"[first: exit {ra.rc}] " + rb.err
    return rb, bad


def seq_nonempty_folder(ctx: Ctx, pr: Probe, d: Path):
    o = d / "out"
    o.mkdir(exist_ok=True)
    (o / "mine.txt").write_text("keep me")
    before = snapshot(o)
    r = ctx.run(["run", P1, "-o", o, *FAST], timeout=60)
    bad = contract(r, {2})
    if snapshot(o) != before:
        bad.append("the folder's files were changed")
    pr.shown = f"mkdir {o}; echo keep > {o}/mine.txt; treadsim run {P1} -o {o} {' '.join(FAST)}"
    return r, bad


def seq_overwrite_bad_scene(ctx: Ctx, pr: Probe, d: Path):
    o = d / "out"
    r0 = ctx.run(["run", P1, "-o", o, "--overwrite", *FAST], timeout=90)
    before = snapshot(o)
    r = ctx.run(["run", P1, "-o", o, "--overwrite", *FAST, "--set", "sliding.velocity=-1"], timeout=60)
    bad = [f"first run: {b}" for b in contract(r0, {0})] + contract(r, {2})
    if snapshot(o) != before:
        bad.append("the old results were changed")
    pr.shown = f"treadsim run {P1} -o {o} --overwrite {' '.join(FAST)} --set sliding.velocity=-1  # over a finished run"
    return r, bad


def seq_overwrite_ok(ctx: Ctx, pr: Probe, d: Path):
    o = d / "out"
    o.mkdir(exist_ok=True)
    (o / "old.txt").write_text("old")
    r = ctx.run(["run", P1, "-o", o, "--overwrite", *FAST], timeout=90)
    bad = contract(r, {0}) + [f"NaN in {f}" for f in nan_in(o)]
    if r.rc == 0 and not (o / "summary.json").exists():
        bad.append("no summary.json")
    pr.shown = f"mkdir {o}; touch {o}/old.txt; treadsim run {P1} -o {o} --overwrite {' '.join(FAST)}"
    return r, bad


def seq_outputs_minimal(ctx: Ctx, pr: Probe, d: Path):
    o = d / "out"
    r = ctx.run(["run", P1, "-o", o, "--overwrite", "--outputs", "minimal", *FAST], timeout=90)
    bad = contract(r, {0})
    if r.rc == 0:
        extra = sorted(f.name for f in o.iterdir() if f.name not in ("timeseries.csv", "summary.json"))
        if extra:
            bad.append(f"minimal wrote {extra}")
    pr.shown = f"treadsim run {P1} -o {o} --overwrite --outputs minimal {' '.join(FAST)}"
    return r, bad


def seq_lock_stale(ctx: Ctx, pr: Probe, d: Path):
    """A ``.lock`` left by a killed process (no flock held) does not block the next run."""
    o = d / "out"
    o.mkdir(exist_ok=True)
    (o / ".lock").write_text("999999\n")
    r = ctx.run(["run", P1, "-o", o, "--overwrite", *FAST], timeout=90)
    bad = contract(r, {0})
    pr.shown = f"mkdir {o}; echo 999999 > {o}/.lock; treadsim run {P1} -o {o} --overwrite {' '.join(FAST)}"
    return r, bad


# mesh cache ------------------------------------------------------------------------------------

def seq_cache(mutate: Callable | None, expect={0}, env_value: Callable | None = None,
              compare=True, label=""):
    """Mesh into a fresh cache, damage its entries with ``mutate(cache_dir)``, run again:
    the pad is meshed again (a warning at most), the rows those of the first run."""
    def s(ctx: Ctx, pr: Probe, d: Path):
        cache = d / "meshes"
        if cache.exists():
            shutil.rmtree(cache)
        env = {"TREADSIM_MESH_CACHE": str(cache)}
        args1 = ["run", P1, "-o", d / "first", "--overwrite", "--outputs", "minimal", *FAST]
        r1 = ctx.run(args1, env=env, timeout=120)
        bad = [f"first: {b}" for b in contract(r1, {0})]
        note = mutate(cache) if mutate else ""
        env2 = {"TREADSIM_MESH_CACHE": env_value(d) if env_value else str(cache)}
        args2 = ["run", P1, "-o", d / "out", "--overwrite", "--outputs", "minimal", *FAST]
        r2 = ctx.run(args2, env=env2, timeout=120)
        bad += contract(r2, expect)
        if r2.rc == 0:
            bad += [f"NaN in {f}" for f in nan_in(d / "out")]
            if compare and r1.rc == 0:
                diff = same_rows(d / "out" / "timeseries.csv", d / "first" / "timeseries.csv")
                if diff:
                    bad.append(f"rows differ from the first run: {diff}")
        pr.shown = (f"TREADSIM_MESH_CACHE={cache} treadsim run {P1} -o {d}/first {' '.join(FAST)}; "
                    f"{note}; TREADSIM_MESH_CACHE={env2['TREADSIM_MESH_CACHE']} treadsim run {P1} "
                    f"-o {d}/out --overwrite --outputs minimal {' '.join(FAST)}")
        return r2, bad
    return s


def entries(cache: Path) -> list[Path]:
    return sorted(p for p in cache.glob("pad-*") if p.is_dir())


def each_entry(fn: Callable[[Path], None], label: str) -> Callable:
    def m(cache: Path) -> str:
        for e in entries(cache):
            fn(e)
        return label
    return m


def _trunc(path: Path, frac=0.5):
    if path.exists():
        b = path.read_bytes()
        path.write_bytes(b[: int(len(b) * frac)])


def _edit_json(e: Path):
    f = e / "pad.json"
    data = json.loads(f.read_text())
    data["mesh_time_s"] = -1
    f.write_text(json.dumps(data))


def _groups_text(e: Path):
    f = e / "pad.json"
    data = json.loads(f.read_text())
    data["groups"] = "not a table"
    f.write_text(json.dumps(data))


def _replace_entry_by_file(e: Path):
    shutil.rmtree(e)
    e.write_text("not a folder")


def _xdmf_points_elsewhere(e: Path):
    f = e / "pad.xdmf"
    f.write_text(f.read_text().replace("pad.h5", "missing.h5"))


def seq_cache_concurrent(ctx: Ctx, pr: Probe, d: Path):
    """Two runs meshing the same pad into one empty cache at once: both end well, one entry."""
    cache = d / "meshes"
    if cache.exists():
        shutil.rmtree(cache)
    env = {"TREADSIM_MESH_CACHE": str(cache)}
    t0 = time.monotonic()
    a_args = ["run", P1, "-o", d / "a", "--overwrite", "--outputs", "minimal", *FAST]
    b_args = ["run", P1, "-o", d / "b", "--overwrite", "--outputs", "minimal", *FAST]
    a = ctx.popen(a_args, env)
    b = ctx.popen(b_args, env)
    ra, rb = finish(a, a_args, 180, t0), finish(b, b_args, 180, t0)
    bad = [f"a: {x}" for x in contract(ra, {0})] + [f"b: {x}" for x in contract(rb, {0})]
    if ra.rc == rb.rc == 0:
        diff = same_rows(d / "a" / "timeseries.csv", d / "b" / "timeseries.csv")
        if diff:
            bad.append(diff)
    left = [p.name for p in cache.iterdir()] if cache.exists() else []
    if len([x for x in left if x.startswith("pad-")]) != 1 or len(left) != 1:
        bad.append(f"cache holds {left}")
    pr.shown = f"TREADSIM_MESH_CACHE={cache} treadsim run {P1} -o {d}/a ... & (same) -o {d}/b"
    rb.err = f"[a: exit {ra.rc}] " + rb.err
    return rb, bad


# studies ---------------------------------------------------------------------------------------

def study_probe(pid, desc, text_or_fn, extra=(), expect=frozenset({2}), timeout=60, check=None,
                setup_out: Callable | None = None):
    """``study FILE -o DIR/out EXTRA``; the file's text is given or made by ``text_or_fn(d)``."""
    def s(ctx: Ctx, pr: Probe, d: Path):
        text = text_or_fn(d) if callable(text_or_fn) else text_or_fn
        f = write_study(d, text)
        o = d / "out"
        if o.exists():
            shutil.rmtree(o)
        if setup_out:
            setup_out(ctx, o)
        before = snapshot(o)
        args = ["study", f, "-o", o, *extra]
        r = ctx.run(args, timeout=timeout)
        bad = contract(r, set(expect)) + [f"NaN in {x}" for x in nan_in(o)]
        if r.rc not in (0, None) and snapshot(o) != before:
            bad.append("a refused study changed its folder")
        if check:
            bad += check(ctx, d, r)
        pr.shown = shell(args)
        pr.note = f"{f}:\n" + text
        return r, bad
    return Probe(pid, desc, set(expect), seq=s, timeout=timeout)


def rows_of(o: Path) -> list[dict]:
    f = o / "results.csv"
    if not f.exists():
        return []
    with open(f, newline="") as fh:
        return list(csv.DictReader(fh))


def seq_study_stop(sig, resume=True):
    """A study stopped after its first finished case: the finished rows kept; ``--resume``
    runs the rest without redoing a finished case; its results.csv that of the study left alone."""
    def s(ctx: Ctx, pr: Probe, d: Path):
        f = write_study(d, study_text(**SLOW_STUDY))
        o = d / "out"
        if o.exists():
            shutil.rmtree(o)
        args = ["study", f, "-o", o]
        t0 = time.monotonic()
        p = ctx.popen(args)
        hit = wait_for(lambda: len(finished_cases(o)) >= 1, p, t0 + 300)
        sent = False
        if hit and p.poll() is None:
            time.sleep(0.3)
            p.send_signal(sig)
            sent = True
        r = finish(p, args, 400, t0)
        code = 143 if sig == signal.SIGTERM else 130
        bad = [] if sent else ["the study ended before the signal"]
        bad += [f"stop: {b}" for b in contract(r, {code})]
        done = finished_cases(o)
        stamps = {c.name: (c / "result.json").stat().st_mtime_ns for c in done}
        kept = rows_of(o)
        if len(kept) < len(done):
            bad.append(f"stop: results.csv has {len(kept)} rows for {len(done)} finished cases")
        if not resume:
            pr.shown = f"treadsim study {f} -o {o} & (kill -{sig.name} after the first case)"
            r.err = f"[{len(done)} cases finished, {len(kept)} rows] " + r.err
            return r, bad
        r2 = ctx.run(["study", f, "-o", o, "--resume"], timeout=400)
        bad += [f"resume: {b}" for b in contract(r2, {0})]
        for name, st in stamps.items():
            rj = o / "cases" / name / "result.json"
            if not rj.exists() or rj.stat().st_mtime_ns != st:
                bad.append(f"resume redid the finished case {name}")
        if r2.rc == 0:
            ref = ctx.fixture("slow_study", _slow_study_done)
            diff = same_rows(o / "results.csv", ref / "results.csv")
            if diff:
                bad.append(f"results.csv != the study left alone: {diff}")
            bad += [f"NaN in {x}" for x in nan_in(o)]
        pr.shown = (f"treadsim study {f} -o {o} & (kill -{sig.name} after the first case); "
                    f"treadsim study {f} -o {o} --resume")
        r2.err = f"[stop: exit {r.rc}, {len(done)} cases finished: {r.last}] " + r2.err
        return r2, bad
    return s


def seq_study_resume_finished(ctx: Ctx, pr: Probe, d: Path):
    ref = ctx.fixture("study", _study_done)
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    shutil.copytree(ref, o)
    f = str(ctx.root / "p" / "_study" / "study.toml")
    before = {c.name: (c / "result.json").stat().st_mtime_ns for c in finished_cases(o)}
    r = ctx.run(["study", f, "-o", o, "--resume"], timeout=120)
    bad = contract(r, {0})
    after = {c.name: (c / "result.json").stat().st_mtime_ns for c in finished_cases(o)}
    if before != after:
        bad.append("a finished case was redone")
    if len(rows_of(o)) != 3:
        bad.append(f"results.csv has {len(rows_of(o))} rows, want 3")
    pr.shown = f"treadsim study {f} -o {o} --resume   # {o}: the study finished"
    return r, bad


def seq_study_damaged(damage: Callable, label: str, expect={0}):
    def s(ctx: Ctx, pr: Probe, d: Path):
        ref = ctx.fixture("study", _study_done)
        o = d / "out"
        if o.exists():
            shutil.rmtree(o)
        shutil.copytree(ref, o)
        f = str(ctx.root / "p" / "_study" / "study.toml")
        cases = finished_cases(o)
        damage(cases[0])
        r = ctx.run(["study", f, "-o", o, "--resume"], timeout=180)
        bad = contract(r, expect)
        if r.rc == 0:
            diff = same_rows(o / "results.csv", ref / "results.csv")
            if diff:
                bad.append(f"results.csv != the study left alone: {diff}")
            bad += [f"NaN in {x}" for x in nan_in(o)]
            if len(finished_cases(o)) != 3:
                bad.append(f"{len(finished_cases(o))} finished cases after the resume")
        pr.shown = f"(finished study in {o}; {label} of {cases[0].name}) treadsim study {f} -o {o} --resume"
        return r, bad
    return s


def seq_study_other(ctx: Ctx, pr: Probe, d: Path):
    """``--resume`` into a folder that holds another study: refused, folder unchanged."""
    ref = ctx.fixture("study", _study_done)
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    shutil.copytree(ref, o)
    f = write_study(d, study_text(values='[0.5, 0.7]'), name="other.toml")
    before = snapshot(o)
    r = ctx.run(["study", f, "-o", o, "--resume"], timeout=60)
    bad = contract(r, {2})
    if snapshot(o) != before:
        bad.append("the other study's folder was changed")
    pr.shown = f"treadsim study {f} -o {o} --resume   # {o} holds another study"
    return r, bad


def seq_study_again(ctx: Ctx, pr: Probe, d: Path):
    """The same study into its finished folder without --resume: refused (nothing lost) or done."""
    ref = ctx.fixture("study", _study_done)
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    shutil.copytree(ref, o)
    f = str(ctx.root / "p" / "_study" / "study.toml")
    before = snapshot(o)
    r = ctx.run(["study", f, "-o", o], timeout=120)
    bad = contract(r, {0, 2})
    if r.rc == 2 and snapshot(o) != before:
        bad.append("refused but changed the folder")
    if r.rc == 0 and len(rows_of(o)) != 3:
        bad.append("rows lost")
    pr.shown = f"treadsim study {f} -o {o}   # again, no --resume"
    return r, bad


def seq_shard_merge(ctx: Ctx, pr: Probe, d: Path):
    """``--shard 1/2`` and ``2/2`` into one folder, then ``--merge``: the whole study's rows."""
    ref = ctx.fixture("study", _study_done)
    f = str(ctx.root / "p" / "_study" / "study.toml")
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    bad = []
    for sh in ("1/2", "2/2"):
        r = ctx.run(["study", f, "-o", o, "--shard", sh], timeout=120)
        bad += [f"shard {sh}: {b}" for b in contract(r, {0})]
    r = ctx.run(["study", f, "-o", o, "--merge"], timeout=60)
    bad += [f"merge: {b}" for b in contract(r, {0})]
    if r.rc == 0:
        diff = same_rows(o / "results.csv", ref / "results.csv")
        if diff:
            bad.append(f"merged results.csv != the study run whole: {diff}")
    pr.shown = f"treadsim study {f} -o {o} --shard 1/2; ... --shard 2/2; treadsim study {f} -o {o} --merge"
    return r, bad


def seq_merge_partial(ctx: Ctx, pr: Probe, d: Path):
    """``--merge`` with one shard missing: the finished rows and the missing ones named."""
    f = str(ctx.root / "p" / "_study" / "study.toml")
    ctx.fixture("study", _study_done)
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    r0 = ctx.run(["study", f, "-o", o, "--shard", "1/2"], timeout=120)
    r = ctx.run(["study", f, "-o", o, "--merge"], timeout=60)
    bad = [f"shard: {b}" for b in contract(r0, {0})] + contract(r, {0, 2})
    n = len(rows_of(o))
    if r.rc == 0 and n != 2:
        bad.append(f"results.csv has {n} rows, want the 2 finished")
    pr.shown = f"treadsim study {f} -o {o} --shard 1/2; treadsim study {f} -o {o} --merge"
    return r, bad


def seq_case_run(ctx: Ctx, pr: Probe, d: Path):
    """``--list`` then ``--case ID`` (twice: the second must not lose the first's result)."""
    f = str(ctx.root / "p" / "_study" / "study.toml")
    ctx.fixture("study", _study_done)
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    rl = ctx.run(["study", f, "--list"], timeout=60)
    ids = rl.out.split()
    bad = contract(rl, {0})
    if len(ids) != 3:
        return rl, bad + [f"--list gave {len(ids)} ids"]
    r1 = ctx.run(["study", f, "-o", o, "--case", ids[1]], timeout=120)
    r2 = ctx.run(["study", f, "-o", o, "--case", ids[1]], timeout=120)
    bad += [f"first: {b}" for b in contract(r1, {0})] + [f"second: {b}" for b in contract(r2, {0, 2})]
    if not (o / "cases" / ids[1] / "result.json").exists():
        bad.append("the case's result.json is missing")
    pr.shown = f"treadsim study {f} -o {o} --case {ids[1]}  (twice)"
    return r2, bad


def seq_study_parallel(ctx: Ctx, pr: Probe, d: Path):
    """Two whole studies at once into one folder: one is refused by the lock."""
    f = write_study(d, study_text(**SLOW_STUDY))
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    t0 = time.monotonic()
    a = ctx.popen(["study", f, "-o", o])
    wait_for(lambda: (o / ".lock").exists(), a, t0 + 60)
    b = ctx.popen(["study", f, "-o", o])
    rb = finish(b, ["study"], 120, t0)
    a.send_signal(signal.SIGTERM)
    ra = finish(a, ["study"], 200, t0)
    bad = [f"second: {x}" for x in contract(rb, {2})] + [f"first: {x}" for x in contract(ra, {0, 143})]
    pr.shown = f"treadsim study {f} -o {o} & treadsim study {f} -o {o}"
    return rb, bad


def seq_shard_parallel(ctx: Ctx, pr: Probe, d: Path):
    """``--shard 1/2`` and ``--shard 2/2`` at once into one folder (documented as allowed)."""
    ref = ctx.fixture("study", _study_done)
    f = str(ctx.root / "p" / "_study" / "study.toml")
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    t0 = time.monotonic()
    a = ctx.popen(["study", f, "-o", o, "--shard", "1/2"])
    b = ctx.popen(["study", f, "-o", o, "--shard", "2/2"])
    ra, rb = finish(a, ["a"], 180, t0), finish(b, ["b"], 180, t0)
    bad = [f"1/2: {x}" for x in contract(ra, {0})] + [f"2/2: {x}" for x in contract(rb, {0})]
    r = ctx.run(["study", f, "-o", o, "--merge"], timeout=60)
    bad += [f"merge: {x}" for x in contract(r, {0})]
    if r.rc == 0:
        diff = same_rows(o / "results.csv", ref / "results.csv")
        if diff:
            bad.append(f"merged != whole study: {diff}")
    pr.shown = f"treadsim study {f} -o {o} --shard 1/2 & treadsim study {f} -o {o} --shard 2/2; treadsim study {f} -o {o} --merge"
    return r, bad


def seq_study_minimal(ctx: Ctx, pr: Probe, d: Path):
    f = str(ctx.root / "p" / "_study" / "study.toml")
    ref = ctx.fixture("study", _study_done)
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    r = ctx.run(["study", f, "-o", o, "--outputs", "minimal"], timeout=180)
    bad = contract(r, {0})
    if r.rc == 0:
        diff = same_rows(o / "results.csv", ref / "results.csv")
        if diff:
            bad.append(f"results.csv != full study: {diff}")
        pngs = list((o / "cases").rglob("*.png")) + list((o / "cases").rglob("*.bp"))
        if pngs:
            bad.append(f"minimal wrote {len(pngs)} plots/snapshots")
    pr.shown = f"treadsim study {f} -o {o} --outputs minimal"
    return r, bad


def seq_study_set_resume(ctx: Ctx, pr: Probe, d: Path):
    """A finished study resumed with a --set that changes its base: refused or every changed
    case redone, never the old rows passed off as the new scene's."""
    ref = ctx.fixture("study", _study_done)
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    shutil.copytree(ref, o)
    f = str(ctx.root / "p" / "_study" / "study.toml")
    before = snapshot(o)
    r = ctx.run(["study", f, "-o", o, "--resume", "--set", "friction.contact_coefficient=0.2"], timeout=180)
    bad = contract(r, {0, 2})
    if r.rc == 2 and snapshot(o) != before:
        bad.append("refused but changed the folder")
    if r.rc == 0:
        a, b = rows_of(o), rows_of(ref)
        if a and b and a == b:
            bad.append("resume with a changed base kept the old rows as they were")
    pr.shown = f"treadsim study {f} -o {o} --resume --set friction.contact_coefficient=0.2  # {o}: finished"
    return r, bad


def seq_study_sigint_group(ctx: Ctx, pr: Probe, d: Path):
    """Ctrl-C in a terminal signals the whole process group (nice and treadsim)."""
    f = write_study(d, study_text(**SLOW_STUDY))
    o = d / "out"
    if o.exists():
        shutil.rmtree(o)
    args = ["study", f, "-o", o]
    t0 = time.monotonic()
    p = ctx.popen(args)
    hit = wait_for(lambda: len(finished_cases(o)) >= 1, p, t0 + 300)
    if hit and p.poll() is None:
        os.killpg(p.pid, signal.SIGINT)
    r = finish(p, args, 400, t0)
    bad = [] if hit else ["no case finished before the end"]
    bad += contract(r, {130})
    if len(rows_of(o)) < 1:
        bad.append("no row kept")
    pr.shown = f"treadsim study {f} -o {o}  # Ctrl-C (SIGINT to the group) after the first case"
    return r, bad


# --- the table ----------------------------------------------------------------------------------

def probes() -> list[Probe]:
    T: list[Probe] = []
    add = T.append

    # sliding fields ------------------------------------------------------------------------------
    for pid, v, desc in [
        ("S01", "-1", "sliding.velocity negative number"),
        ("S02", '"-1 mm/s"', "sliding.velocity negative unit string"),
        ("S03", '"fast"', "sliding.velocity text"),
        ("S04", '"1 c"', "sliding.velocity '1 c' (pint: the speed of light)"),
        ("S05", '"1e400 m/s"', "sliding.velocity overflows to inf"),
        ("S06", '"1 mm"', "sliding.velocity with a length unit"),
        ("S07", '"nan m/s"', "sliding.velocity NaN"),
        ("S08", '""', "sliding.velocity empty string"),
        ("S09", "true", "sliding.velocity a boolean"),
        ("S10", "[1]", "sliding.velocity a list"),
        ("S11", '"1/0 m/s"', "sliding.velocity arithmetic is not evaluated"),
        ("S12", "inf", "sliding.velocity TOML inf"),
    ]:
        add(bad_set(pid, desc, P1, f"sliding.velocity={v}"))
    add(ok_set("S13", "sliding.velocity '1 mm/s' (control, valid)", P1, 'sliding.velocity="1 mm/s"'))
    add(ok_set("S14", "sliding.velocity 10 m/s (fast but valid)", P1, "sliding.velocity=10",
               expect={0, 3}))
    for pid, v, desc in [
        ("S15", "-1", "sliding.start negative"),
        ("S16", '"10 m"', "sliding.start with a length unit"),
        ("S17", '"nan s"', "sliding.start NaN"),
        ("S18", '"soon"', "sliding.start text"),
    ]:
        add(bad_set(pid, desc, P1, f"sliding.start={v}"))
    add(ok_set("S19", "sliding.start after time.end (never slides)", P1, 'sliding.start="100 s"',
               expect={0, 2}))
    add(ok_set("S20", "sliding.start = 0 (slides from the first step)", P1, "sliding.start=0",
               expect={0, 3}))
    add(Probe("S21", "sliding.distance 0", {2}, args=lambda d: ["run", P1, "-o", d / "out",
              "--overwrite", *COARSE, "--set", "sliding.distance=0"], check=nothing_written))
    add(Probe("S22", "sliding.distance negative", {2}, args=lambda d: ["run", P1, "-o", d / "out",
              "--overwrite", *COARSE, "--set", 'sliding.distance="-1 mm"'], check=nothing_written))
    add(Probe("S23", "sliding.distance with time.end also set (the scene sets it)", {2},
              args=lambda d: ["run", P1, "-o", d / "out", "--overwrite", *COARSE,
                              "--set", 'sliding.distance="2 mm"'], check=nothing_written))
    add(Probe("S24", "sliding.distance with velocity 0", {2},
              args=lambda d: ["run", B1, "-o", d / "out", "--overwrite", *COARSE,
                              "--set", 'sliding.distance="2 mm"'], check=nothing_written))
    add(Probe("S25", "sliding.distance 1e400 m", {2}, args=lambda d: ["run", P1, "-o", d / "out",
              "--overwrite", *COARSE, "--set", 'sliding.distance="1e400 m"'], check=nothing_written))
    add(Probe("S26", "sliding.distance text", {2}, args=lambda d: ["run", P1, "-o", d / "out",
              "--overwrite", *COARSE, "--set", 'sliding.distance="far"'], check=nothing_written))
    add(bad_set("S27", "unknown field sliding.speed", P1, "sliding.speed=1"))

    # block.tilt / pivot ---------------------------------------------------------------------------
    add(bad_set("B01", "block.tilt unknown choice", P1, 'block.tilt="wobbly"'))
    add(bad_set("B02", "block.tilt a number", P1, "block.tilt=1"))
    add(ok_set("B03", "block.tilt free, rigid block (valid)", P1, 'block.tilt="free"', expect={0, 3}))
    add(ok_set("B04", "block.tilt free, compliant layer (valid)", P1, 'block.tilt="free"',
               "effects.block=compliant", expect={0, 3}))
    add(bad_set("B05", "block.pivot_offset 1 m, outside the block", P1, 'block.tilt="free"',
                'block.pivot_offset="1 m"'))
    add(ok_set("B06", "block.pivot_offset -5 mm inside (valid)", P1, 'block.tilt="free"',
               'block.pivot_offset="-5 mm"', expect={0, 3}))
    add(bad_set("B07", "block.pivot_offset text", P1, 'block.tilt="free"', 'block.pivot_offset="abc"'))
    add(bad_set("B08", "block.pivot_offset in seconds", P1, 'block.tilt="free"', 'block.pivot_offset="5 s"'))
    add(ok_set("B09", "block.pivot_offset with the tilt held", P1, 'block.pivot_offset="5 mm"',
               expect={0, 2}))
    add(bad_set("B10", "block.pivot_offset exactly at the edge (12.5 mm)", P1, 'block.tilt="free"',
                'block.pivot_offset="12.5 mm"', expect={0, 2, 3}))
    add(bad_set("B11", "unknown field block.stiffness", P1, "block.stiffness=1"))
    add(bad_set("B12", "block.pivot_offset NaN", P1, 'block.tilt="free"', 'block.pivot_offset="nan m"'))

    # geometry.shape ------------------------------------------------------------------------------
    add(bad_set("G01", "geometry.shape.kind unknown", P1, 'geometry.shape.kind="wedge"'))
    add(bad_set("G02", "shape tilt without rise", P1, 'geometry.shape.kind="tilt"'))
    add(bad_set("G03", "shape tilt, rise text", P1, 'geometry.shape.kind="tilt"', 'geometry.shape.rise="abc"'))
    add(ok_set("G04", "shape tilt, rise 1 m (huge)", P1, 'geometry.shape.kind="tilt"',
               'geometry.shape.rise="1 m"', expect={0, 2, 3}))
    add(ok_set("G05", "shape tilt, rise -20 um (reversed pad, valid)", P1, 'geometry.shape.kind="tilt"',
               'geometry.shape.rise="-20 um"', expect={0, 3}))
    add(bad_set("G06", "shape tilt-flat, flat_length 0", P1, 'geometry.shape.kind="tilt-flat"',
                'geometry.shape.rise="10 um"', "geometry.shape.flat_length=0"))
    add(bad_set("G07", "shape tilt-flat, flat_length longer than the block", P1,
                'geometry.shape.kind="tilt-flat"', 'geometry.shape.rise="10 um"',
                'geometry.shape.flat_length="30 mm"'))
    add(bad_set("G08", "shape step without step_length", P1, 'geometry.shape.kind="step"',
                'geometry.shape.step_height="10 um"'))
    add(ok_set("G09", "shape step, negative step_height", P1, 'geometry.shape.kind="step"',
               'geometry.shape.step_height="-10 um"', 'geometry.shape.step_length="5 mm"',
               expect={0, 2, 3}))
    add(bad_set("G10", "shape crown, crown_radius 0", P1, 'geometry.shape.kind="crown"',
                "geometry.shape.crown_radius=0"))
    add(bad_set("G11", "shape crown, negative crown_radius", P1, 'geometry.shape.kind="crown"',
                'geometry.shape.crown_radius="-1 m"'))
    add(bad_set("G12", "shape tilt on a grooves pad (not allowed)", GROOVES,
                'geometry.shape.kind="tilt"', 'geometry.shape.rise="10 um"', plan=True))
    add(bad_set("G13", "shape flat with a stray rise", P1, 'geometry.shape.kind="flat"',
                'geometry.shape.rise="10 um"'))
    add(bad_set("G14", "geometry.shape a string, not a table", P1, 'geometry.shape="tilt"'))
    add(bad_set("G15", "shape step_length longer than the block", P1, 'geometry.shape.kind="step"',
                'geometry.shape.step_height="10 um"', 'geometry.shape.step_length="1 m"'))

    # fluid / cavitation / load / friction ----------------------------------------------------------
    add(bad_set("F01", "fluid.model power-law without consistency", P1, 'fluid.model="power-law"',
                "fluid.flow_index=0.5"))
    add(bad_set("F02", "fluid.model herschel-bulkley without yield_stress", P1,
                'fluid.model="herschel-bulkley"', "fluid.consistency=1.0", "fluid.flow_index=0.5"))
    add(bad_set("F03", "fluid.model unknown", P1, 'fluid.model="bingham"'))
    add(bad_set("F04", "power-law flow_index 0", P1, 'fluid.model="power-law"',
                "fluid.consistency=1.0", "fluid.flow_index=0"))
    add(bad_set("F05", "fluid.viscosity 0", P1, "fluid.viscosity=0"))
    add(bad_set("F06", "fluid.viscosity negative unit string", P1, 'fluid.viscosity="-1 Pa*s"'))
    add(bad_set("F07", "fluid.cavitation_pressure positive", P1, 'fluid.cavitation_pressure="1 kPa"'))
    add(bad_set("F08", "newtonian with a yield_stress", P1, 'fluid.yield_stress="10 Pa"'))
    add(ok_set("F09", "power-law fluid, sliding (valid)", P1, 'fluid.model="power-law"',
               "fluid.consistency=1.0", "fluid.flow_index=0.5", expect={0, 3}, timeout=150))
    add(bad_set("F10", "herschel-bulkley negative yield_stress", P1, 'fluid.model="herschel-bulkley"',
                "fluid.consistency=1.0", "fluid.flow_index=0.5", 'fluid.yield_stress="-1 Pa"'))
    add(bad_set("E01", "effects.cavitation unknown choice", P1, 'effects.cavitation="yes"'))
    add(ok_set("E02", "mass-conserving cavitation, rigid tilted slider", TILTED,
               'effects.cavitation="mass-conserving"', 'geometry.shape.rise="-20 um"', expect={0, 3},
               timeout=150, base=COARSE + ["--set", "time.end=12s", "--set", 'time.outputs=["11 s"]']))
    add(ok_set("E03", "mass-conserving cavitation, compliant layer", P1,
               'effects.cavitation="mass-conserving"', "effects.block=compliant", expect={0, 3}, timeout=150))
    add(ok_set("E04", "mass-conserving cavitation with the iterative solver", P1,
               'effects.cavitation="mass-conserving"', "effects.block=compliant",
               'numerics.linear_solver="iterative"', expect={0, 2}, timeout=150))
    add(bad_set("E05", "effects.block unknown choice", P1, 'effects.block="plastic"'))
    add(ok_set("L01", "load.mode gap, rigid sliding", P1, 'load.mode="gap"', expect={0, 3}))
    add(ok_set("L02", "load.mode gap, compliant sliding", P1, 'load.mode="gap"',
               "effects.block=compliant", expect={0, 3}))
    add(bad_set("L03", "load.mode unknown", P1, 'load.mode="torque"'))
    add(ok_set("L04", "load.mode gap with a free tilt", P1, 'load.mode="gap"', 'block.tilt="free"',
               expect={0, 2, 3}))
    add(bad_set("L05", "load.initial_separation 0", P1, "load.initial_separation=0"))
    add(ok_set("L06", "load.mode gap, cavitating tilted slider", TILTED, 'load.mode="gap"',
               'effects.cavitation="mass-conserving"', 'geometry.shape.rise="-20 um"',
               expect={0, 3}, timeout=150, base=COARSE + ["--set", "time.end=12s", "--set", 'time.outputs=["11 s"]']))
    add(bad_set("R01", "friction.contact_coefficient negative", P1, "friction.contact_coefficient=-0.1"))
    add(bad_set("R02", "friction.contact_coefficient text", P1, 'friction.contact_coefficient="abc"'))
    add(bad_set("R03", "friction.contact_coefficient 1e400", P1, "friction.contact_coefficient=1e400"))
    add(bad_set("R04", "friction.contact_coefficient with a unit", P1, 'friction.contact_coefficient="0.5 mm"'))
    add(ok_set("R05", "friction.contact_coefficient 0 (valid)", P1, "friction.contact_coefficient=0"))
    add(bad_set("R06", "friction.contact_coefficient NaN", P1, "friction.contact_coefficient=nan"))

    # interface ---------------------------------------------------------------------------------
    vdw = 'interface.model="van-der-waals"'
    add(bad_set("I01", "interface.model unknown", P1, 'interface.model="casimir"'))
    add(bad_set("I02", "van-der-waals without hamaker_constant", P1, vdw))
    add(bad_set("I03", "hamaker_constant 0", P1, vdw, "interface.hamaker_constant=0"))
    add(ok_set("I04", "hamaker_constant negative (dewetting, valid)", P1, vdw,
               'interface.hamaker_constant="-1e-20 J"', expect={0, 3}))
    add(bad_set("I05", "hamaker_constant 1 J (huge)", P1, vdw, 'interface.hamaker_constant="1 J"'))
    add(bad_set("I06", "hamaker_constant text", P1, vdw, 'interface.hamaker_constant="abc"'))
    add(bad_set("I07", "hamaker_constant in metres", P1, vdw, 'interface.hamaker_constant="1e-19 m"'))
    add(bad_set("I08", "exponential interface without decay_length", P1, 'interface.model="exponential"',
                'interface.pressure_scale="1 MPa"'))
    add(bad_set("I09", "exponential decay_length 1 mm (> 1 um)", P1, 'interface.model="exponential"',
                'interface.pressure_scale="1 MPa"', 'interface.decay_length="1 mm"'))
    add(bad_set("I10", "exponential pressure_scale 0", P1, 'interface.model="exponential"',
                "interface.pressure_scale=0", 'interface.decay_length="0.5 nm"'))
    add(bad_set("I11", "hamaker_constant given with model none", P1, 'interface.hamaker_constant="1e-19 J"'))
    add(ok_set("I12", "van-der-waals 1e-19 J, sliding compliant (valid)", P1, vdw,
               'interface.hamaker_constant="1e-19 J"', "effects.block=compliant", expect={0, 3}, timeout=150))
    add(bad_set("I13", "hamaker_constant NaN", P1, vdw, 'interface.hamaker_constant="nan J"'))
    add(bad_set("I14", "hamaker_constant -1e400 J", P1, vdw, 'interface.hamaker_constant="-1e400 J"'))

    # --set syntax, scene files, time -----------------------------------------------------------
    add(bad_set("X01", "--set without '='", P1, "sliding.velocity"))
    add(bad_set("X02", "--set an unknown section", P1, "slidng.velocity=1"))
    add(bad_set("X03", "--set a section to a number", P1, "sliding=5"))
    add(bad_set("X04", "--set an empty value", P1, "sliding.velocity="))
    add(bad_set("X05", "--set time.end 0", P1, "time.end=0"))
    add(bad_set("X06", "--set time.outputs beyond time.end", P1, 'time.outputs=["100 s"]'))
    add(Probe("X07", "scene file missing", {2}, args=lambda d: ["run", d / "nope.toml", *out(d)]))
    add(Probe("X08", "scene is a folder", {2}, args=lambda d: ["run", d, *out(d)]))
    add(Probe("X09", "scene is not TOML", {2}, args=lambda d: ["run", d / "bad.toml", *out(d)],
              setup=lambda c, d: (d / "bad.toml").write_text("[sliding\nvelocity = 1 mm/s\n")))
    add(Probe("X10", "scene is binary garbage", {2}, args=lambda d: ["run", d / "bin.toml", *out(d)],
              setup=lambda c, d: (d / "bin.toml").write_bytes(b"\xff\xfe\x00\x01" * 64)))
    add(Probe("X11", "scene is empty", {2}, args=lambda d: ["run", d / "empty.toml", *out(d)],
              setup=lambda c, d: (d / "empty.toml").write_text("")))
    add(Probe("X12", "--set a key with an index out of range on a sliding scene", {2},
              args=run_scene(P1, "geometry.levels[3].channel_width=1")))

    # PETSc options ---------------------------------------------------------------------------
    comp = ["--set", "effects.block=compliant"]
    for pid, opts, exp, desc in [
        ("P01", ["-ksp_type", "bogus"], {2, 3}, "PETSc: bogus ksp_type"),
        ("P02", ["-ksp_rtol", "-1"], {0, 2, 3}, "PETSc: negative ksp_rtol"),
        ("P03", ["-pc_type", "nonsense"], {2, 3}, "PETSc: bogus pc_type"),
        ("P04", ["-snes_max_it", "0"], {0, 3}, "PETSc: snes_max_it 0"),
        ("P05", ["-ksp_max_it", "abc"], {0, 2, 3}, "PETSc: ksp_max_it text"),
        ("P06", ["notanoption"], {0, 2}, "PETSc: a word that is not an option"),
        ("P07", ["-snes_type", "bogus"], {2, 3}, "PETSc: bogus snes_type"),
        ("P08", ["-snes_rtol", "-5"], {0, 2, 3}, "PETSc: negative snes_rtol"),
    ]:
        add(Probe(pid, desc + " (compliant sliding run)", exp, timeout=90, check=no_nan,
                  args=(lambda o: lambda d: ["run", P1, "-o", d / "out", "--overwrite", *FAST,
                                            *comp, "--", *o])(opts)))
    add(Probe("P09", "PETSc: bogus ksp_type on the reduced method", {2, 3}, timeout=90, check=no_nan,
              args=lambda d: ["run", P1, "-o", d / "out", "--overwrite", *FAST, "--", "-ksp_type", "bogus"]))
    add(Probe("P10", "numerics.petsc_options with a bogus type", {2, 3}, timeout=90, check=no_nan,
              args=run_scene(P1, 'numerics.petsc_options={ksp_type="bogus"}', "effects.block=compliant")))

    # outputs / folders ---------------------------------------------------------------------------
    add(Probe("O01", "--outputs minimal writes only timeseries.csv and summary.json", {0},
              seq=seq_outputs_minimal, timeout=90))
    add(Probe("O02", "--outputs unknown value", {2},
              args=lambda d: ["run", P1, *out(d), *FAST, "--outputs", "none"]))
    add(Probe("O03", "--outputs empty", {2}, args=lambda d: ["run", P1, *out(d), *FAST, "--outputs", ""]))
    add(Probe("O04", "study --outputs unknown value", {2},
              args=lambda d: ["study", str(REPO / "studies" / "demo_sliding.toml"), *out(d), "--outputs", "all"]))
    add(Probe("D01", "-o is a file", {2}, args=lambda d: ["run", P1, "-o", d / "afile", *FAST],
              setup=lambda c, d: (d / "afile").write_text("x")))
    add(Probe("D02", "-o under a file", {2}, args=lambda d: ["run", P1, "-o", d / "afile" / "sub", *FAST],
              setup=lambda c, d: (d / "afile").write_text("x")))
    add(Probe("D03", "-o unwritable (a name too long for the file system)", {2},
              args=lambda d: ["run", P1, "-o", d / ("x" * 300), *FAST]))
    add(Probe("D04", "-o unwritable (read-only folder; root passes chmod)", {0, 2} if os.geteuid() == 0 else {2},
              args=lambda d: ["run", P1, "-o", d / "ro" / "out", *FAST],
              setup=lambda c, d: ((d / "ro").mkdir(exist_ok=True), os.chmod(d / "ro", 0o555))))
    add(Probe("D05", "existing non-empty folder without --overwrite: refused, untouched", {2},
              seq=seq_nonempty_folder))
    add(Probe("D06", "existing non-empty folder with --overwrite", {0}, seq=seq_overwrite_ok, timeout=90))
    add(Probe("D07", "two runs at once on one folder: one refused by the lock", {2},
              seq=seq_two_runs, timeout=300))
    add(Probe("D08", "run --overwrite stopped by SIGTERM keeps the old results", {143},
              seq=seq_overwrite_stopped, timeout=300))
    add(Probe("D09", "-o empty string", {2}, args=lambda d: ["run", P1, "-o", "", *FAST]))
    add(Probe("D10", "--overwrite with a bad scene keeps the old results", {2},
              seq=seq_overwrite_bad_scene, timeout=150))
    add(Probe("D11", "a stale .lock file (no process) does not block a run", {0},
              seq=seq_lock_stale, timeout=90))
    add(Probe("D12", "study -o is a file", {2},
              args=lambda d: ["study", str(REPO / "studies" / "demo_sliding.toml"), "-o", d / "afile"],
              setup=lambda c, d: (d / "afile").write_text("x")))

    # mesh cache ----------------------------------------------------------------------------------
    add(Probe("C01", "TREADSIM_MESH_CACHE=off", {0}, seq=seq_cache(None, env_value=lambda d: "off"),
              timeout=240))
    add(Probe("C02", "mesh cache, a warm entry reused (same rows)", {0}, seq=seq_cache(None), timeout=240))
    add(Probe("C03", "mesh cache: pad.h5 truncated", {0},
              seq=seq_cache(each_entry(lambda e: _trunc(e / "pad.h5"), "truncate pad.h5")), timeout=240))
    add(Probe("C04", "mesh cache: pad.xdmf garbage", {0},
              seq=seq_cache(each_entry(lambda e: (e / "pad.xdmf").write_text("<<garbage"), "garbage pad.xdmf")),
              timeout=240))
    add(Probe("C05", "mesh cache: pad.h5 removed", {0},
              seq=seq_cache(each_entry(lambda e: (e / "pad.h5").unlink(), "rm pad.h5")), timeout=240))
    add(Probe("C06", "mesh cache: an entry folder emptied", {0},
              seq=seq_cache(each_entry(lambda e: [f.unlink() for f in e.iterdir()], "empty pad-*")),
              timeout=240))
    add(Probe("C07", "mesh cache: pad.json replaced by {}", {0},
              seq=seq_cache(each_entry(lambda e: (e / "pad.json").write_text("{}"), "pad.json = {}")),
              timeout=240))
    add(Probe("C08", "mesh cache: pad.json edited (digest no longer matches)", {0},
              seq=seq_cache(each_entry(_edit_json, "edit pad.json")), timeout=240))
    add(Probe("C09", "mesh cache: TREADSIM_MESH_CACHE is a file", {0, 2},
              seq=seq_cache(None, env_value=lambda d: (d / "cachefile").write_text("x") and str(d / "cachefile")),
              timeout=240))
    add(Probe("C10", "mesh cache: TREADSIM_MESH_CACHE under a file (cannot be made)", {0, 2},
              seq=seq_cache(None, env_value=lambda d: (d / "cachefile").write_text("x") and str(d / "cachefile" / "m")),
              timeout=240))
    add(Probe("C11", "mesh cache: an entry replaced by a plain file", {0},
              seq=seq_cache(each_entry(_replace_entry_by_file, "pad-* replaced by a file")), timeout=240))
    add(Probe("C12", "mesh cache: pad.msh truncated", {0},
              seq=seq_cache(each_entry(lambda e: _trunc(e / "pad.msh", 0.1), "truncate pad.msh")), timeout=240))
    add(Probe("C13", "mesh cache: pad.xdmf points to a missing .h5 (digest fixed up? no)", {0},
              seq=seq_cache(each_entry(_xdmf_points_elsewhere, "xdmf -> missing.h5")), timeout=240))
    add(Probe("C14", "mesh cache: two runs mesh one pad into an empty cache at once", {0},
              seq=seq_cache_concurrent, timeout=240))
    add(Probe("C15", "mesh cache: a stale temporary folder beside the entries", {0},
              seq=seq_cache(lambda c: ((c / ".tmp-pad-stale").mkdir(), (c / ".tmp-pad-stale" / "pad.h5").write_text("x"),
                                       "stale tmp")[-1]), timeout=240))
    add(Probe("C16", "mesh cache: pad.json groups not a table", {0},
              seq=seq_cache(each_entry(_groups_text, "groups = text")), timeout=240))

    # checkpoints ---------------------------------------------------------------------------------
    add(Probe("K01", "SIGTERM mid-run, then --resume: rows of the run left alone", {0},
              seq=seq_stop_resume(signal.SIGTERM), timeout=600))
    add(Probe("K02", "SIGINT mid-run, then --resume: rows of the run left alone", {0},
              seq=seq_stop_resume(signal.SIGINT), timeout=600))
    add(Probe("K03", "resume a stopped run (copy): rows of the run left alone", {0},
              seq=seq_resume_copy(None, {0}), timeout=300))
    add(Probe("K04", "resume with --set: refused", {2},
              seq=seq_resume_copy(None, {2}, extra=["--set", "sliding.velocity=2"]), timeout=120))
    add(Probe("K05", "resume with a SCENE: refused", {2},
              seq=seq_resume_copy(None, {2}, extra=[P1]), timeout=120))
    add(Probe("K06", "resume with --overwrite: refused", {2},
              seq=seq_resume_copy(None, {2}, extra=["--overwrite"]), timeout=120))
    add(Probe("K07", "resume with -o: refused", {2},
              seq=seq_resume_copy(None, {2}, extra=["-o", "/tmp/elsewhere"]), timeout=120))
    add(Probe("K08", "resume a finished run: refused, untouched", {2}, seq=seq_resume_finished, timeout=300))
    add(Probe("K09", "resume a folder that does not exist", {2},
              args=lambda d: ["run", "--resume", d / "nothing"]))
    add(Probe("K10", "resume an empty folder", {2}, args=lambda d: ["run", "--resume", d / "empty"],
              setup=lambda c, d: (d / "empty").mkdir(exist_ok=True)))
    add(Probe("K11", "resume: last checkpoint truncated -> warning, the one before", {0},
              seq=seq_resume_copy(truncate_last_rank, {0}), timeout=300))
    add(Probe("K12", "resume: every checkpoint emptied -> one line, exit 2", {2},
              seq=seq_resume_copy(truncate_all, {2}), timeout=120))
    add(Probe("K13", "resume: last complete.json garbage", {0, 2},
              seq=seq_resume_copy(garbage_complete, {0, 2}), timeout=300))
    add(Probe("K14", "resume: checkpoint/ removed", {2},
              seq=seq_resume_copy(remove_checkpoints, {2}), timeout=120))
    add(Probe("K15", "resume: last rank-0.npz random bytes", {0},
              seq=seq_resume_copy(swap_npz_for_random, {0}), timeout=300))
    add(Probe("K16", "resume: every complete.json = {}", {2},
              seq=seq_resume_copy(empty_complete_all, {2}), timeout=120))
    add(Probe("K17", "resume: last complete.json removed (incomplete) -> the one before", {0},
              seq=seq_resume_copy(remove_last_complete, {0}), timeout=300))
    add(Probe("K18", "resume: timeseries.csv removed (rows live in the checkpoint)", {0, 2},
              seq=seq_resume_copy(remove_timeseries, {0, 2}), timeout=300))
    add(Probe("K19", "resume with PETSc options after --", {0, 2},
              seq=seq_resume_copy(None, {0, 2}, extra=["--", "-ksp_type", "preonly"]), timeout=300))
    add(Probe("K20", "resume a reduced-method run folder (no checkpoint)", {2},
              args=lambda d: ["run", "--resume", d / "out"],
              setup=lambda c, d: c.run(["run", P1, "-o", d / "out", "--overwrite", *FAST], timeout=90)))
    add(Probe("K21", "two resumes of one folder at once: one refused", {0, 2},
              seq=seq_resume_twice, timeout=400))
    add(Probe("K22", "stop, resume, stop the resume, resume: rows of the run left alone", {0},
              seq=seq_stop_twice, timeout=600))
    add(Probe("K23", "two SIGTERMs in a row: ends at once, then resumes", {143},
              seq=seq_double_signal, timeout=600))
    add(Probe("K24", "SIGTERM 1 s into start-up (before any step)", {143},
              seq=seq_early_signal(signal.SIGTERM, 1.0), timeout=150))
    add(Probe("K25", "SIGINT 4 s in (during set-up/compilation)", {130},
              seq=seq_early_signal(signal.SIGINT, 4.0), timeout=150))
    add(Probe("K26", "run --resume without a DIR", {2}, args=lambda d: ["run", "--resume"]))
    add(Probe("K27", "resume with --outputs minimal: refused", {2},
              seq=seq_resume_copy(None, {2}, extra=["--outputs", "minimal"]), timeout=120))

    # studies -------------------------------------------------------------------------------------
    add(study_probe("Y01", "study: empty sweep values", study_text(values="[]")))
    add(study_probe("Y02", "study: values of the wrong kind (text for a viscosity)",
                    study_text(values='["thick", "thin"]')))
    add(study_probe("Y03", "study: unknown study key", study_text(head="colour = 'red'\n")))
    add(study_probe("Y04", "study: zip of unequal lengths",
                    study_text(extra='combine = "zip"', sweep_extra='\n[[sweep]]\nkey = "sliding.velocity"\nvalues = ["1 mm/s"]\n')))
    add(study_probe("Y05", "study: unknown sweep key", study_text(key="sliding.speed")))
    add(study_probe("Y06", "study: sweep without a key", study_text().replace('key = "fluid.viscosity"\n', "")))
    add(study_probe("Y07", "study: labels count differs from values",
                    study_text(sweep_extra='labels = ["a", "b"]\n')))
    add(study_probe("Y08", "study: a repeated value", study_text(values="[1.4, 1.4]")))
    add(study_probe("Y09", "study: unknown metric", study_text().replace(STUDY_METRICS, '["speed_of_sound"]')))
    add(study_probe("Y10", "study: base scene missing", study_text(scene="/nonexistent/scene.toml")))
    add(study_probe("Y11", "study: combine unknown", study_text(extra='combine = "cross"')))
    add(study_probe("Y12", "study: log range with a negative end", study_text(values="{log = [-1, 2, 3]}")))
    add(study_probe("Y13", "study: lin range with count 0", study_text(values="{lin = [1, 2, 0]}")))
    add(study_probe("Y14", "study: sliding.velocity sweep with a negative value (all checked first)",
                    study_text(key="sliding.velocity", values='["1 mm/s", "-1 mm/s"]')))
    add(study_probe("Y15", "study: sweep of a unit string 'fast'",
                    study_text(key="sliding.velocity", values='["fast"]')))
    add(study_probe("Y16", "study: values a table for a plain value",
                    study_text(values="[{a = 1}]")))
    add(study_probe("Y17", "study: not TOML", "title = \n[[sweep\n"))
    add(study_probe("Y18", "study: ranks_per_case 0", study_text(extra="ranks_per_case = 0")))
    add(study_probe("Y19", "study: sweep key of wrong type (a number)", study_text().replace('key = "fluid.viscosity"', "key = 5")))
    add(study_probe("Y20", "study: values not a list (a string)", study_text(values='"1.4"')))
    add(study_probe("Y21", "study: too many cases (log count 20000)", study_text(values="{log = [1, 2, 20000]}")))
    add(study_probe("Y22", "study: metrics not a list", study_text().replace(STUDY_METRICS, '"final_contact"')))
    add(study_probe("Y23", "study: same key swept twice",
                    study_text(sweep_extra='\n[[sweep]]\nkey = "fluid.viscosity"\nvalues = [3.0]\n')))
    add(study_probe("Y24", "study: sweep of geometry.shape.rise on a flat pad",
                    study_text(key="geometry.shape.rise", values='["10 um"]'), expect={0, 2}, timeout=120))
    add(study_probe("Y25", "study: sliding metric argument given",
                    study_text().replace(STUDY_METRICS, '["break_loose_friction 3"]')))
    for pid, sh, desc in [("Y30", "0/2", "--shard 0/2"), ("Y31", "3/2", "--shard 3/2"),
                          ("Y32", "a/b", "--shard a/b"), ("Y33", "", "--shard ''"),
                          ("Y34", "1/0", "--shard 1/0"), ("Y35", "-1/2", "--shard -1/2"),
                          ("Y36", "1/2/3", "--shard 1/2/3")]:
        add(study_probe(pid, "study: " + desc, study_text(), extra=["--shard", sh]))
    add(study_probe("Y37", "study: --shard 1/2 --list", study_text(), extra=["--shard", "1/2", "--list"],
                    expect={0}))
    add(study_probe("Y38", "study: --case unknown id", study_text(), extra=["--case", "no-such-case"]))
    add(study_probe("Y39", "study: --case ''", study_text(), extra=["--case", ""]))
    add(study_probe("Y40", "study: --merge of an empty folder", study_text(), extra=["--merge"],
                    setup_out=lambda c, o: o.mkdir(parents=True)))
    add(study_probe("Y41", "study: --merge of a missing folder", study_text(), extra=["--merge"]))
    add(study_probe("Y42", "study: --merge with --case", study_text(), extra=["--merge", "--case", "x"]))
    add(study_probe("Y43", "study: --set a bad base value", study_text(), extra=["--set", "sliding.velocity=-1"]))
    add(study_probe("Y44", "study: --set an unknown key", study_text(), extra=["--set", "sliding.speed=1"]))
    add(study_probe("Y45", "study: --set the swept key", study_text(), extra=["--set", "fluid.viscosity=5"],
                    expect={0, 2}, timeout=180))
    add(study_probe("Y46", "study: --set a valid base change (runs)", study_text(),
                    extra=["--set", "friction.contact_coefficient=0.3"], expect={0}, timeout=180,
                    check=lambda c, d, r: [] if r.rc != 0 or len(rows_of(d / "out")) == 3 else ["not 3 rows"]))
    add(study_probe("Y47", "study: into a non-empty folder that is not a study", study_text(),
                    setup_out=lambda c, o: (o.mkdir(parents=True), (o / "mine.txt").write_text("x"))))
    add(study_probe("Y48", "study: --case and --shard together", study_text(), extra=["--case", "x", "--shard", "1/2"]))
    add(study_probe("Y49", "study: --merge of a folder holding a plain run", study_text(), extra=["--merge"],
                    setup_out=lambda c, o: (o.mkdir(parents=True), (o / "summary.json").write_text("{}"))))
    add(Probe("Y50", "study: resume a finished study (nothing redone)", {0}, seq=seq_study_resume_finished, timeout=300))
    add(Probe("Y51", "study: resume, one case's result.json truncated (redone, warning)", {0},
              seq=seq_study_damaged(lambda c: _trunc(c / "result.json", 0.5), "result.json truncated"), timeout=300))
    add(Probe("Y52", "study: resume, one case's timeseries.csv emptied", {0},
              seq=seq_study_damaged(lambda c: (c / "timeseries.csv").write_text(""), "timeseries.csv emptied"), timeout=300))
    add(Probe("Y53", "study: resume, one case's result.json = {}", {0},
              seq=seq_study_damaged(lambda c: (c / "result.json").write_text("{}"), "result.json = {}"), timeout=300))
    add(Probe("Y54", "study: resume into another study's folder: refused, untouched", {2},
              seq=seq_study_other, timeout=300))
    add(Probe("Y55", "study: run again into its finished folder without --resume", {0, 2},
              seq=seq_study_again, timeout=300))
    add(Probe("Y56", "study: --shard 1/2, 2/2, --merge = the whole study", {0}, seq=seq_shard_merge, timeout=400))
    add(Probe("Y57", "study: --merge with a shard missing", {0, 2}, seq=seq_merge_partial, timeout=300))
    add(Probe("Y58", "study: --list, then --case ID twice", {0, 2}, seq=seq_case_run, timeout=300))
    add(Probe("Y59", "study: SIGINT after the first case, --resume: nothing redone, rows of the study left alone", {0},
              seq=seq_study_stop(signal.SIGINT), timeout=900))
    add(Probe("Y60", "study: SIGTERM after the first case keeps its rows", {143},
              seq=seq_study_stop(signal.SIGTERM, resume=False), timeout=500))
    add(Probe("Y61", "study: two whole studies at once into one folder: one refused", {2},
              seq=seq_study_parallel, timeout=400))
    add(Probe("Y62", "study: --shard 1/2 and 2/2 at once into one folder, then --merge", {0},
              seq=seq_shard_parallel, timeout=400))
    add(Probe("Y63", "study: --outputs minimal (same results.csv, no plots)", {0}, seq=seq_study_minimal, timeout=300))
    add(Probe("Y64", "study: --resume with a --set changing the base", {0, 2}, seq=seq_study_set_resume, timeout=300))
    add(Probe("Y65", "study: Ctrl-C to the process group after the first case", {130},
              seq=seq_study_sigint_group, timeout=500))
    add(study_probe("Y66", "study: --list of the tiny study", study_text(), extra=["--list"], expect={0}))
    add(study_probe("Y67", "study: base a number", 'title = "x"\nbase = 5\n[[sweep]]\nkey = "fluid.viscosity"\nvalues = [1.0]\n'))
    add(study_probe("Y68", "study: hierarchy.levels on a pad without levels",
                    study_text(key="hierarchy.levels", values="[0, 1]")))

    # plan on each scene and sliding variants ---------------------------------------------------
    for f in sorted(SCENES.glob("*.toml")):
        add(Probe(f"N{len([p for p in T if p.id.startswith('N')]) + 1:02d}", f"plan {f.name}", {0},
                  args=(lambda f: lambda d: ["plan", str(f)])(f), timeout=120))
    for sets, desc, exp in [
        (['block.tilt="free"', "effects.block=compliant"], "plan: free tilt, compliant", {0}),
        (['effects.cavitation="mass-conserving"'], "plan: mass-conserving cavitation, rigid", {0}),
        (['load.mode="gap"'], "plan: load.mode gap", {0}),
        (['sliding.velocity="-1 mm/s"'], "plan: negative sliding velocity", {2}),
        (['interface.model="van-der-waals"', "interface.hamaker_constant=0"], "plan: hamaker 0", {2}),
        (["effects.block=elastic"], "plan: elastic block sliding", {0}),
        (['sliding.distance="5 mm"', "time.end=1"], "plan: distance and time.end", {2}),
    ]:
        n = len([p for p in T if p.id.startswith("N")]) + 1
        add(Probe(f"N{n:02d}", desc, exp, args=plan_scene(P1, *sets)))
    add(Probe(f"N{len([p for p in T if p.id.startswith('N')]) + 1:02d}", "plan: sliding.distance (no time.end)",
              {0}, args=lambda d: ["plan", d / "dist.toml"],
              setup=lambda c, d: (d / "dist.toml").write_text(
                  re.sub(r'(?m)^end = "65 s"$', "", Path(P1).read_text()).replace(
                      'start = "10 s"', 'start = "10 s"\ndistance = "5 mm"'))))
    return T


# --- running and the table ----------------------------------------------------------------------

def shell(argv) -> str:
    import shlex
    return "treadsim " + " ".join(shlex.quote(str(a)) for a in argv)


def run_probe(ctx: Ctx, pr: Probe) -> tuple[Res | None, list[str]]:
    d = ctx.dir(pr.id)
    try:
        if pr.setup:
            pr.setup(ctx, d)
        if pr.seq:
            res, bad = pr.seq(ctx, pr, d)
        else:
            argv = pr.args(d) if callable(pr.args) else pr.args
            pr.shown = shell(argv)
            res = ctx.run(argv, timeout=pr.timeout, env=pr.env)
            bad = contract(res, pr.expect)
            if pr.check:
                bad += pr.check(ctx, d, res)
        return res, bad
    except Exception as e:  # a probe that could not be set up or a fixture that failed
        return None, [f"probe error: {type(e).__name__}: {e}"]


def short(text: str, n: int) -> str:
    text = " ".join(text.split())
    return text if len(text) <= n else text[: n - 1] + "…"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="+", metavar="ID", help="run only these probes")
    ap.add_argument("--list", action="store_true", help="list the probes and exit")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    ap.add_argument("--root", help="temporary folder to use (default: a new one)")
    a = ap.parse_args()
    table = probes()
    ids = [p.id for p in table]
    assert len(ids) == len(set(ids)), "duplicate probe ids"
    if a.list:
        for p in table:
            print(f"{p.id:5} {p.expected():9} {p.desc}")
        print(f"{len(table)} probes")
        return 0
    if a.only:
        want = {x.upper() for x in a.only}
        unknown = want - set(ids)
        if unknown:
            print(f"probe.py: unknown id(s): {' '.join(sorted(unknown))}", file=sys.stderr)
            return 2
        table = [p for p in table if p.id in want]
    bin_ = os.environ.get("TREADSIM_BIN") or (
        str(REPO / ".venv" / "bin" / "treadsim") if (REPO / ".venv" / "bin" / "treadsim").exists()
        else shutil.which("treadsim"))
    if not bin_:
        print("probe.py: no treadsim command (make venv, or set TREADSIM_BIN)", file=sys.stderr)
        return 2
    root = Path(a.root) if a.root else Path(tempfile.mkdtemp(prefix="treadsim-probe-"))
    root.mkdir(parents=True, exist_ok=True)
    ctx = Ctx(root, bin_)
    t_all = time.monotonic()
    fails, results = [], []
    print(f"{'id':5} {'description':58} {'expect':9} {'got':52} verdict", flush=True)
    for pr in table:
        t0 = time.monotonic()
        res, bad = run_probe(ctx, pr)
        secs = time.monotonic() - t0
        got = ("timeout" if res and res.timed_out else f"{res.rc}") if res else "-"
        last = res.last if res else ""
        verdict = "ok" if not bad else "FAIL"
        print(f"{pr.id:5} {short(pr.desc, 58):58} {pr.expected():9} "
              f"{short(got + ' ' + last, 52):52} {verdict} ({secs:.0f}s)", flush=True)
        if bad:
            fails.append((pr, res, bad))
        results.append(verdict)
    wall = time.monotonic() - t_all
    print(f"\n{len(results)} probes: {results.count('ok')} ok, {results.count('FAIL')} FAIL, "
          f"{wall:.0f} s wall")
    for pr, res, bad in fails:
        print(f"\nFAIL {pr.id} {pr.desc}\n  command: {pr.shown}\n  problems: {'; '.join(bad)}")
        if res:
            print(f"  exit {res.rc}; stderr: {short(res.err, 600)}")
        if pr.note:
            print("  " + pr.note.strip().replace("\n", "\n    "))
    if a.keep or a.root:
        print(f"\nprobe folder: {root}")
    else:
        shutil.rmtree(root, ignore_errors=True)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
