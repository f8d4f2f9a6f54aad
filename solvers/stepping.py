"""Variable-step BDF2 in log time, its local error estimate and the step-size controller.

Time is ``tau = ln t``, so a step is a relative time step ``dt / t`` and many decades cost a
few dozen steps each. The state is the block separation u (m). The first step is BDF1.
The local error of BDF2 is estimated from the distance to a quadratic predictor through the
last three accepted levels (Milne's device, constants for variable steps). Pure arithmetic:
no mesh, no PETSc; ``integrate`` drives it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class StepControl:
    """Step-size rules, all in log time (a step of ``x`` is ``dt / t = e^x - 1``).

    Attributes:
        tolerance: relative local error per step, |du| / u.
        first_step: first log-time step.
        max_step: largest log-time step (keeps the curves and milestones resolved).
        min_step: smallest log-time step before the run gives up.
        max_growth: largest ratio of consecutive steps (BDF2 is zero-stable below 1 + sqrt 2).
        safety: factor on the optimal step.
        sliding_start: the time sliding begins, s (inf: never); the loop hits it exactly.
        sliding_step: after ``sliding_start``, the largest time step, s (a fraction of the
            sliding time scale L/U), and the first step after the start.
    """

    tolerance: float = 1e-4
    first_step: float = 1e-2
    max_step: float = math.log(10.0) / 8
    min_step: float = 1e-9
    max_growth: float = 2.0
    safety: float = 0.9
    sliding_start: float = math.inf
    sliding_step: float = math.inf

    def step_cap(self, t: float) -> float:
        """The largest log-time step from time ``t`` (s): ``max_step``, and after the sliding
        start the one of ``sliding_step``."""
        if t >= self.sliding_start * (1 - 1e-12):
            return min(self.max_step, math.log1p(self.sliding_step / t))
        return self.max_step


@dataclass
class History:
    """Accepted levels: log times and separations (m), newest last (at most three kept)."""

    tau: list = field(default_factory=list)
    u: list = field(default_factory=list)

    def push(self, tau: float, u: float) -> None:
        self.tau = (self.tau + [tau])[-3:]
        self.u = (self.u + [u])[-3:]


def step_towards(tau: float, h: float, tau_target: float) -> tuple[float, bool]:
    """The step to try from ``tau`` with a wanted step ``h`` towards the next target time:
    ``(step, hits_target)``. A step within 5 % of the target lands on it; one that would
    leave less than a step to go is halved into two even steps (no sliver)."""
    if tau + 1.05 * h >= tau_target:
        return tau_target - tau, True
    if tau + 2 * h > tau_target:
        return (tau_target - tau) / 2, False
    return h, False


def bdf_coefficients(history: History, h: float) -> tuple[list[float], int]:
    """BDF weights of a step ``h``: ``du/dtau = c[0] u_new + c[1] u_n + c[2] u_n-1``.

    Returns:
        (weights per unit log time, order): BDF1 on the first step, then variable-step BDF2.
    """
    if len(history.u) < 2:
        return [1.0 / h, -1.0 / h, 0.0], 1
    h1 = history.tau[-1] - history.tau[-2]
    w = h / h1
    return [(1 + 2 * w) / ((1 + w) * h), -(1 + w) / h, w * w / ((1 + w) * h)], 2


def bdf_rest(c: list[float], values: list[float]) -> float:
    """The part of the BDF rate from the stored levels ``values`` (oldest first)."""
    past = values[::-1]
    return sum(ci * vi for ci, vi in zip(c[1:], past))


def predict(history: History, h: float) -> float:
    """Extrapolation of u to ``tau_n + h`` through the stored levels (m)."""
    taus, us = history.tau, history.u
    t_new = taus[-1] + h
    total = 0.0
    for i, (ti, ui) in enumerate(zip(taus, us)):
        w = 1.0
        for j, tj in enumerate(taus):
            if j != i:
                w *= (t_new - tj) / (ti - tj)
        total += w * ui
    return total


def error_estimate(history: History, h: float, u_new: float) -> float:
    """Relative local error of the step to ``u_new`` (m), from the predictor gap.

    With three levels, BDF2's error is ``Cc / (Cc + Cp)`` of the gap to the quadratic
    predictor (Cc, Cp: the error constants of corrector and predictor for these steps).
    With fewer levels the whole gap to the lower-order predictor is taken (an upper bound).
    """
    return error_gap(history, h, u_new) / abs(u_new)


def error_gap(history: History, h: float, u_new):
    """Estimated local error of the step to ``u_new`` (same unit and shape: a number or a
    numpy array of nodal values): ``Cc / (Cc + Cp)`` of the gap to the predictor with three
    levels, the whole gap with fewer."""
    gap = abs(u_new - predict(history, h))
    if len(history.u) == 3:
        h1 = history.tau[-1] - history.tau[-2]
        h2 = history.tau[-2] - history.tau[-3]
        cc = h * h * (h + h1) ** 2 / (6 * (2 * h + h1))
        cp = h * (h + h1) * (h + h1 + h2) / 6
        gap = gap * (cc / (cc + cp))
    return gap


def error_order(history: History) -> int:
    """Power of h in the error estimate after ``history`` (1, 2, then 3)."""
    return len(history.u)


def next_step(control: StepControl, h: float, err: float, order: int) -> float:
    """Proposed next log-time step after a step ``h`` with relative error ``err``."""
    if err <= 0.0:
        factor = control.max_growth
    else:
        factor = control.safety * (control.tolerance / err) ** (1.0 / order)
    factor = min(control.max_growth, max(0.1, factor))
    return min(control.max_step, h * factor)
