"""The one time loop: adaptive BDF2 steps in log time on any ``blocks.BlockModel``.

Drives a block model from ``t0`` to ``t_end``: its initial state first, then each step is
predicted (extrapolation through the last levels), solved, checked (``admissible``), judged by
the model's local error norm (``stepping``), and either accepted (handed to ``on_step``) or
rolled back (``restore``) and retried smaller. Output times, the sliding start and the end
are hit exactly; after the sliding start the steps are capped on the sliding time scale
(``StepControl.step_cap``). Every
decision is made from numbers that are the same on every rank, so ``mpiexec -n N`` takes the
same steps as a serial run. The drain outflow is integrated with the same BDF weights as u, so
the discrete volume balance holds to solver precision. Before every step attempt, outside any
PETSc callback, ``treadsim.interrupt.check`` raises ``Interrupted`` when the run was signalled
(every accepted level was handed to ``on_step`` before); a solve signalled mid-way ends at its
next residual and raises it too, the block restored to the last level. Nothing here writes
files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from treadsim import interrupt
from treadsim.errors import SolverError

from .blocks import Level
from .stepping import (History, StepControl, bdf_coefficients, bdf_rest, error_order,
                       next_step, predict, step_towards)


class StepFailure(SolverError):
    """No step could be taken at the smallest step size (exit code 3)."""


@dataclass
class Stats:
    """Counts of a run; ``step_log`` holds (t, log-time step, "accepted" or why rejected)."""

    steps: int = 0
    rejected_error: int = 0
    rejected_solve: int = 0
    rejected_positivity: int = 0
    snes_iterations: int = 0
    ksp_iterations: int = 0
    step_log: list = field(default_factory=list)

    @property
    def rejected(self) -> int:
        return self.rejected_error + self.rejected_solve + self.rejected_positivity


@dataclass
class Loop:
    """The time loop between two steps, as a checkpoint keeps it (``treadsim/checkpoint.py``):
    log time ``tau``, the next step ``h`` (both in log time), the BDF histories of u (m) and
    of the outflow (m^3), and the target times (s) still to hit."""

    tau: float
    h: float
    hist: History
    outflow: History
    targets: list


def integrate(block, u0: float, t0: float, t_end: float, outputs: list[float],
              control: StepControl, on_step, stats: Stats | None = None, *,
              checkpoint=None, resume=None) -> Stats:
    """Integrate a block model from a uniform film ``u0`` (m) at ``t0`` to ``t_end`` (s).

    Args:
        block: a ``blocks.BlockModel`` (``RigidFilm``, ``CompliantFilm``).
        u0: separation at t0, m.  t0, t_end: s, 0 < t0 < t_end.
        outputs: times (s) to hit exactly; those outside (t0, t_end] are ignored.
        control: step-size rules (``tolerance``: the model's relative error per step).
        on_step: called with each accepted ``Level``, the initial one first.
        stats: counters to fill (a new ``Stats`` when None).
        checkpoint: a ``treadsim.checkpoint.Checkpointer``, called with the loop's state
            between two steps after each output time, when it is ``due()``, and when the run
            is interrupted; None: no checkpoints.
        resume: a ``Loop`` to go on from (the block model and ``stats``
            restored to it already), instead of the initial state.

    Raises:
        StepFailure: when a step fails at ``control.min_step``.
        Interrupted: on SIGINT/SIGTERM (``treadsim.interrupt``), between steps or within a
            solve.
    """
    stats = stats or Stats()
    comm = block.comm
    events = {control.sliding_start} if t0 < control.sliding_start < t_end else set()
    targets = sorted({t for t in outputs if t0 < t < t_end} | events | {t_end})
    out_set = set(outputs)
    if resume is None:
        u_init = block.initial_state(u0, t0, stats)
        hist, outflow = History(), History()
        hist.push(math.log(t0), u_init)
        outflow.push(math.log(t0), 0.0)
        on_step(Level(t0, u_init, 0.0, 0.0, False, 0))
        block.save()
        h = control.first_step
        tau = math.log(t0)
    else:
        tau, h, hist, outflow, targets = (resume.tau, resume.h, resume.hist, resume.outflow,
                                          resume.targets)
    due = False
    while targets:
        if checkpoint is not None:
            loop = Loop(tau, h, hist, outflow, targets)
            if due or checkpoint.due():
                checkpoint(loop, stats)
                due = False
            try:
                interrupt.check(comm)
            except interrupt.Interrupted:
                checkpoint(loop, stats)
                raise
        else:
            interrupt.check(comm)
        target = targets[0]
        h = min(h, control.step_cap(math.exp(tau)))
        h_step, hit = step_towards(tau, h, math.log(target))
        t_new = target if hit else math.exp(tau + h_step)
        # the step between the times solved at: every stored log time is ln t of its time,
        # as a block model's own histories keep it (blocks.FRACTION_LEVELS)
        h_try = math.log(t_new) - tau
        c, _ = bdf_coefficients(hist, h_try)
        u_n = hist.u[-1]
        try:
            res = block.solve_step(t_new, c[0], bdf_rest(c, hist.u), u_n,
                                   predict(hist, h_try))
        except interrupt.Interrupted:  # signalled during the solve: as between two steps
            block.restore()
            if checkpoint is not None:
                checkpoint(loop, stats)
            raise
        stats.snes_iterations += res.snes_iterations
        stats.ksp_iterations += res.ksp_iterations
        why = None
        if not res.converged:
            why, stats.rejected_solve = "solve", stats.rejected_solve + 1
            h_new = h_try / 4
        elif not block.admissible(u_new := block.state()):
            why, stats.rejected_positivity = "u <= 0", stats.rejected_positivity + 1
            h_new = h_try / 4
        else:
            err = block.error(hist, h_try, u_new)
            h_new = next_step(control, h_try, err, error_order(hist))
            if err > control.tolerance:
                why, stats.rejected_error = "error", stats.rejected_error + 1
                h_new = min(h_new, h_try / 2)
        if why is not None:
            block.restore()
            stats.step_log.append((t_new, h_try, why))
            if h_step <= control.min_step:
                raise block.step_failure(why, math.exp(tau), u_n, res, control.min_step)
            h = max(h_new, control.min_step)
            continue
        rate = block.drain_outflow_rate()
        out_new = (t_new * rate - bdf_rest(c, outflow.u)) / c[0]
        tau = math.log(t_new)
        hist.push(tau, u_new)
        outflow.push(tau, out_new)
        block.save()
        stats.steps += 1
        stats.step_log.append((t_new, h_try, "accepted"))
        if hit:
            targets.pop(0)
            due = t_new in out_set
        on_step(Level(t_new, u_new, rate, out_new, hit and t_new in out_set,
                      res.snes_iterations))
        h = h_new
    return stats
