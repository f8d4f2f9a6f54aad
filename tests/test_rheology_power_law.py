"""Power-law films squeezed by a rigid block, against closed forms.

A strip of width w drained at x = +-w/2 (closed y sides: the exact 1D problem) squeezes at
``dh/dt = -(2n/(2n+1)) (h/2)^(2+1/n) (p0 (n+2) / (K (w/2)^(n+1)))^(1/n)``, a disc of radius R
at ``dh/dt = -2 (2n/(2n+1)) (h/2)^(2+1/n) (p0 (n+3) / (K R^(n+1)))^(1/n)`` (Stefan's law at
n = 1): both ``dh/dt = -C h^(2+1/n)``, so the time to thin from h1 to h2 is
``(h2^-(1+1/n) - h1^-(1+1/n)) / ((1 + 1/n) C)``.
"""

import math

import numpy as np
import pytest

from compliant_cases import compliant_scene
from solver_cases import P0, U0, run_film, scene

from treadsim.fem import MPI
from treadsim.outputs.run_output import crossing_time
from treadsim.problem import resolve
from treadsim.run import run_scene

H1, H2 = 30e-6, 3e-6
"""The two gaps between which the time to thin is measured, m."""


def squeeze_constant(n, K, driving):
    """C of ``dh/dt = -C h^(2+1/n)`` (the strip's; a disc's is twice it) for the driving
    gradient ``p0 (n+2) / a^(n+1)`` (strip) or ``p0 (n+3) / R^(n+1)`` (disc)."""
    m = 1 / n
    return (2 * n / (2 * n + 1)) * 0.5 ** (2 + m) * (driving / K) ** m


def time_between(C, n, h1=H1, h2=H2):
    m = 1 / n
    return (h2 ** -(1 + m) - h1 ** -(1 + m)) / ((1 + m) * C)


def measured_time(levels, h1=H1, h2=H2):
    """The time (s) the run took from h1 to h2 (crossings interpolated in log u, log t)."""
    return thinning_time([lv.t for lv in levels], [lv.u for lv in levels], h1, h2)


def thinning_time(t, u, h1=H1, h2=H2):
    log_u = np.log(u)
    return crossing_time(t, log_u, math.log(h2)) - crossing_time(t, log_u, math.log(h1))


def power_law(K, n):
    return {"model": "power-law", "consistency": K, "flow_index": n}


@pytest.mark.parametrize("n, K", [pytest.param(0.4, 10.0, marks=pytest.mark.slow), (1.6, 0.5)])
def test_power_law_strip_thins_as_the_closed_form(n, K):
    w = 0.01
    C = squeeze_constant(n, K, P0 * (n + 2) / (w / 2) ** (n + 1))
    end = time_between(C, n, U0, 2.5e-6)
    sc = scene({"kind": "rectangle", "length": w, "width": 1e-3, "drained_sides": ["x-", "x+"]},
               fluid=power_law(K, n), mesh_size=2.0, tol=1e-5, end=end)
    assert resolve(sc).effects["method"]["choice"] == "full"
    _, levels, _ = run_film(sc)
    assert measured_time(levels) / time_between(C, n) == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("n, K", [(0.5, 10.0), (1.0, 1.4)])
@pytest.mark.slow
def test_power_law_disc_thins_as_the_closed_form_and_stefan_at_n_1(n, K):
    """The polygonal rim's area A_h (< pi R^2) is the disc of radius sqrt(A_h/pi) the mesh
    solves: the closed form is taken at that radius (time ~ R^((n+1)/n))."""
    R = 5e-3
    C = 2 * squeeze_constant(n, K, P0 * (n + 3) / R ** (n + 1))
    if n == 1.0:  # Stefan: dh/dt = -2 p0 h^3 / (3 eta R^2)
        assert C == pytest.approx(2 * P0 / (3 * K * R**2), rel=1e-14)
    sc = scene({"kind": "disc", "radius": R}, fluid=power_law(K, n), mesh_size=0.5, tol=1e-5,
               end=time_between(C, n, U0, 2.5e-6))
    film, levels, _ = run_film(sc)
    radius = math.sqrt(film.area / math.pi)
    expected = time_between(C, n) * (radius / R) ** ((n + 1) / n)
    assert measured_time(levels) / expected == pytest.approx(1.0, abs=3e-3)


def test_newton_converges_for_a_strongly_shear_thinning_film():
    """n = 0.3: the conductance ~ |grad p|^(1/n - 1) = |grad p|^2.33 vanishes where the
    gradient does (the first solve starts from p = 0); no step is lost to a failed solve."""
    n, K, w = 0.3, 20.0, 0.01
    C = squeeze_constant(n, K, P0 * (n + 2) / (w / 2) ** (n + 1))
    sc = scene({"kind": "rectangle", "length": w, "width": 1e-3, "drained_sides": ["x-", "x+"]},
               fluid=power_law(K, n), mesh_size=2.0, tol=1e-4,
               end=time_between(C, n, U0, 2e-6))
    _, levels, stats = run_film(sc)
    assert stats.rejected_solve == 0
    assert stats.snes_iterations < 8 * stats.steps
    assert measured_time(levels) / time_between(C, n) == pytest.approx(1.0, abs=3e-3)


@pytest.mark.slow
def test_the_compliant_layer_takes_the_law_and_is_the_rigid_strip_when_stiff():
    """The compliant layer builds its film rows from the same flux terms: with its moduli
    scaled by 1e6 the layer barely deflects and the strip thins as the rigid closed form."""
    n, K, w = 0.5, 10.0, 0.01
    C = squeeze_constant(n, K, P0 * (n + 2) / (w / 2) ** (n + 1))
    sc = compliant_scene(
        geometry={"kind": "rectangle", "length": w, "width": 1e-3, "drained_sides": ["x-", "x+"]},
        surface={"model": "smooth"}, fluid=power_law(K, n),
        load={"nominal_pressure": P0, "initial_separation": U0},
        time={"start": 1e-6, "end": time_between(C, n, U0, 2.5e-6)},
        numerics={"time_tolerance": 1e-4, "mesh_size": 2.0})
    result = run_scene(sc, None, MPI.COMM_WORLD, [], progress=False, modulus_scale=1e6)
    assert result.summary["effects"]["block"]["choice"] == "compliant"
    measured = thinning_time(result.series["time_s"], result.series["separation_m"])
    assert measured / time_between(C, n) == pytest.approx(1.0, abs=5e-3)
