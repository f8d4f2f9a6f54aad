"""The sliding slot of a non-Newtonian film: the exact flux of the combined flow (from the
velocity profile, integrated here with scipy's adaptive quadrature), the coupled slot law the
film solves with (``treadsim.physics.rheology.sliding_slot``: Gauss-Legendre across the gap,
docs/rheology.md) and the decoupled flux (the law's slot flux plus the Couette flux ``U h / 2``,
what the film used before), with the pressure gradient along the sliding direction. No FE.

The exact flow: the substrate (z = 0) moves at U, the block (z = h) stands, the shear stress
is ``tau(z) = tau_0 + p' z``; the shear rate is the law's inverse, signed,
``du/dz = sign(tau) ((|tau| - tau_y)_+ / K)^(1/n)``, ``tau_0`` is the root of
``int_0^h du/dz dz = -U``, and the flux is
``q = U h + int_0^h (h - z) du/dz dz``. The magnitude of its pressure part ``q - U h / 2`` is
compared with the coupled law's and the decoupled one, ``q_slot(|p'|)``.

    .venv/bin/python benchmarks/rheology_sliding.py
"""

from __future__ import annotations

import time
import warnings

import numpy as np
from scipy.integrate import IntegrationWarning, quad
from scipy.optimize import brentq

from treadsim.physics.rheology import FlowLaw, HerschelBulkley, PowerLaw, sliding_slot

H = 10e-6


def _rate(law: FlowLaw, tau: float) -> float:
    excess = abs(tau) - law.yield_stress
    return 0.0 if excess <= 0 else np.sign(tau) * (excess / law.consistency) ** (1 / law.flow_index)


def exact_pressure_flux(law: FlowLaw, gradient: float, speed: float) -> float:
    """q - U h / 2 (m^2/s) of the combined flow at dp/dx = ``gradient`` (Pa/m) and substrate
    speed ``speed`` (m/s)."""
    def integral(tau0, weight):
        breaks = [z for z in ([(law.yield_stress - tau0) / gradient,
                               (-law.yield_stress - tau0) / gradient] if gradient else [])
                  if 0 < z < H]
        return quad(lambda z: weight(z) * _rate(law, tau0 + gradient * z), 0, H,
                    points=breaks or None, epsabs=0, epsrel=1e-10, limit=400)[0]

    span = 10 * (law.shear_stress(speed / H) + abs(gradient) * H + law.yield_stress + 1.0)
    tau0 = brentq(lambda t: integral(t, lambda z: 1.0) + speed, -span, span, xtol=1e-14,
                  rtol=1e-13)
    return speed * H + integral(tau0, lambda z: H - z) - speed * H / 2


def coupled_pressure_flux(law: FlowLaw, gradient: float, speed: float) -> float:
    """q - U h / 2 (m^2/s) of ``sliding_slot``, the film's coupled slot law."""
    flow = sliding_slot(law, np.array([H]), np.array([[gradient, 0.0]]),
                        np.array([[speed, 0.0]]))
    return float(flow.flux[0, 0]) - speed * H / 2


def main():
    warnings.simplefilter("ignore", IntegrationWarning)  # round-off near the plug's edges
    mu, tau_y = 1.0, 100.0
    bingham = HerschelBulkley(mu, 1.0, tau_y)
    print("Bingham (mu_p = 1 Pa s, tau_y = 100 Pa, h = 10 um): the pressure flux against "
          "dp/dx over the Newtonian one at mu_p, G h^3 / (12 mu_p)\n")
    print("| G h / (2 tau_y) | mu_p U / h over tau_y | exact | coupled | decoupled |")
    print("|---|---|---|---|---|")
    for wall in (0.5, 1.5, 3.0):
        gradient = wall * 2 * tau_y / H
        newtonian = gradient * H**3 / (12 * mu)
        for couette in (0.0, 0.1, 1.0, 10.0):
            speed = couette * tau_y * H / mu
            exact = abs(exact_pressure_flux(bingham, gradient, speed)) / newtonian
            coupled = abs(coupled_pressure_flux(bingham, gradient, speed)) / newtonian
            decoupled = bingham.slot_flux(H, gradient) / newtonian
            print(f"| {wall:g} | {couette:g} | {exact:.4f} | {coupled:.4f} | {decoupled:.4f} |")
    n, K = 0.4, 10.0
    power = PowerLaw(K, n)
    print(f"\nPower law (n = {n}, K = {K:g} Pa s^n): the pressure flux over the slot flux "
          "alone, against the Couette shear rate U/h over the pressure flow's wall shear rate "
          "(G h / (2K))^(1/n)\n")
    print("| U/h over the wall shear rate | exact / slot flux | coupled / slot flux |")
    print("|---|---|---|")
    gradient = 1e7
    wall_rate = (gradient * H / (2 * K)) ** (1 / n)
    for ratio in (0.0, 0.3, 1.0, 3.0, 10.0):
        exact = abs(exact_pressure_flux(power, gradient, ratio * wall_rate * H))
        coupled = abs(coupled_pressure_flux(power, gradient, ratio * wall_rate * H))
        slot = power.slot_flux(H, gradient)
        print(f"| {ratio:g} | {exact / slot:.4f} | {coupled / slot:.4f} |")
    largest = 0.0
    for law in (bingham, power):
        for wall in (0.5, 1.5, 3.0):
            gradient = wall * 2 * tau_y / H if law is bingham else wall * 2e6
            for speed in (1e-5, 1e-4, 1e-3):
                exact = exact_pressure_flux(law, gradient, speed) + speed * H / 2
                coupled = coupled_pressure_flux(law, gradient, speed) + speed * H / 2
                largest = max(largest, abs(coupled - exact) / abs(exact))
    print(f"\nLargest |coupled - exact| / |exact| of the whole flux over 18 more cases: "
          f"{largest:.1e}")
    rng = np.random.default_rng(1)
    points = 10000
    gap = rng.uniform(5e-6, 50e-6, points)
    gradients = rng.normal(0.0, 1e7, (points, 2))
    speeds = np.zeros((points, 2))
    speeds[:, 0] = 1e-3
    for law, name in ((bingham, "Bingham"), (power, "power law n = 0.4")):
        t0 = time.perf_counter()
        flow = sliding_slot(law, gap, gradients, speeds)
        t1 = time.perf_counter()
        sliding_slot(law, gap, gradients, speeds, guess=flow.wall_stress)
        t2 = time.perf_counter()
        print(f"{name}: {points} points in {t1 - t0:.3f} s cold ({flow.iterations} Newton "
              f"iterations), {t2 - t1:.3f} s from the converged stress (one film residual)")


if __name__ == "__main__":
    main()
