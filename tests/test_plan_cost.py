"""``treadsim plan``'s cost model against measured runs (treadsim/plan.py).

The model estimates a serial run on an idle machine, i.e. its CPU time; the cores here are
shared with other jobs, which stretch wall times by the load (3-5x seen) but hardly the CPU
time of the run's own process. So each run is measured by the CPU seconds (user + system) of
its process, from ``os.wait4``, and the estimate must be within 2x of that for three scenes
that load the model differently: fixed costs (Block1, one solve), a time-stepped run (Block1,
full method, ~100 steps of Newton), a table of ~40 solves on 43,000 dofs with meshing
(grooves3 at mesh size 2), and the elastic block's 3D body (Block1's squeeze at mesh size 2 to
10 s: 8,149 body unknowns, ~800 coupling solves, most of the run's time)."""

import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, SCENES, run_cli

CASES = [("block1.toml", []),
         ("block1.toml", ["numerics.method=full"]),
         ("grooves3.toml", ["numerics.mesh_size=2"]),
         ("protocol_block1.toml", ["sliding.velocity=0", "effects.block=elastic",
                                   "numerics.mesh_size=2", "time.end=10"])]


def _cpu_seconds(args: list, env: dict) -> float:
    """CPU time (user + system, s) of ``python -m treadsim ARGS`` in its own process."""
    p = subprocess.Popen([sys.executable, "-m", "treadsim", *args], cwd=ROOT, env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0, p.stderr.read()
    return usage.ru_utime + usage.ru_stime


@pytest.mark.parametrize("scene,sets", CASES,
                         ids=["block1", "block1-full", "grooves3", "block1-elastic"])
@pytest.mark.slow
def test_plan_estimate_is_within_2x_of_the_runs_cpu_time(tmp_path, scene, sets):
    env = dict(os.environ, TREADSIM_MESH_CACHE=str(tmp_path / "meshes"), OMP_NUM_THREADS="1")
    given = [w for s in sets for w in ("--set", s)]
    plan = subprocess.run([sys.executable, "-m", "treadsim", "plan", SCENES / scene, *given],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert plan.returncode == 0, plan.stderr
    cost = plan.stdout.splitlines()[-1]
    estimate = float(cost.split("estimated ")[1].split(" s")[0])
    cpu = _cpu_seconds(["-q", "run", SCENES / scene, "-o", tmp_path / "run", *given], env)
    print(f"{scene} {sets}: plan {estimate:.3g} s, run {cpu:.3g} s CPU, ratio {estimate / cpu:.2f}")
    assert 0.5 <= estimate / cpu <= 2.0, (estimate, cpu, cost)


def _rectangle_mean_psi(a: float, b: float, terms: int = 50) -> float:
    """<psi> (m^2) of an a x b rectangle drained on all sides, -Lap psi = 1: the series of
    the torsion function (Timoshenko and Goodier, s. 109), a <= b."""
    k = np.arange(terms)
    n = 2 * k + 1
    tail = np.sum(np.tanh(n * np.pi * b / (2 * a)) / n**5)
    return a**2 / 12 * (1 - 192 * a / (np.pi**5 * b) * tail)


def test_plan_shows_the_block_rules_numbers(tmp_path):
    """``plan`` prints the block rule's numbers: the confined width sqrt(12 <psi>) / h0 against
    the rectangle's series, and under sliding the friction moment mu_c h0 / sqrt(12 <psi>)."""
    a, b, h0, mu = 25e-3, 50e-3, 6e-3, 0.5
    width = np.sqrt(12 * _rectangle_mean_psi(a, b))
    for sets, moment in ((["sliding.velocity=0", "effects.block=elastic"], 0.0),
                         (["effects.block=compliant"], mu * h0 / width)):
        given = [w for s in sets for w in ("--set", s)]
        plan = run_cli("plan", SCENES / "protocol_block1.toml", *given)
        assert plan.returncode == 0, plan.stderr
        rule = next(line for line in plan.stdout.splitlines() if line.startswith("block rule:"))
        print(rule)
        shown = float(rule.split("sqrt(12 <psi>) / h0 = ")[1].split(" ")[0])
        assert shown == pytest.approx(width / h0, rel=2e-3)
        shown_moment = float(rule.split("F_x h0 / (F_N L) = ")[1].split(" ")[0])
        assert shown_moment == pytest.approx(moment, rel=2e-3, abs=1e-12)
