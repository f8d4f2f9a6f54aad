"""A film with a yield stress (Bingham, Herschel-Bulkley) squeezed by a rigid block: the stall
film, the centre pressure, the algebraic approach and the stall time, against closed forms and
a 1D reference written here.

The strip of half-width a is meshed as its half, drained at x+ and closed at x- (the mirror
line of the symmetric strip), so that the stall pressure ``p = G_y (a - x)`` with its kink at
the centre is a P1 function. At stall the wall stress is tau_y everywhere: ``G_y = 2 tau_y/h``
and the load ``G_y a^2 / 2 = p0 a`` give ``h_stall = tau_y w / (2 p0)`` (w = 2a) and the
centre pressure ``2 p0``; for a disc ``p = G_y (R - r)`` gives ``2 tau_y R / (3 p0)`` and
``3 p0``.

The 1D reference: with ``q(x) = -x dh/dt`` and the Buckingham-Reiner flux
``q = Q0 f(s)``, ``Q0 = h^3 G_y / (24 mu_p)``, ``f(s) = (s-1)^2 (2s+1)/s^2``, ``s = G/G_y``,
the load ``int_0^a x G dx = p0 a`` becomes ``J(s_a) = h / (2 h_stall)`` with
``J(s) = s/2 - int_1^s f^2 / (2 f(s)^2)`` (parts), ``s_a`` the gradient at the drained edge,
and ``dh/dt = -Q0 f(s_a) / a``: an ODE in h alone, integrated by scipy. Near stall
``J = 1/2 + 2 (s_a - 1)/5`` gives ``h - h_stall ~ 32 mu_p w / (25 tau_y t)``.
"""

import dataclasses
import math
import warnings

import numpy as np
import pytest
from scipy.integrate import IntegrationWarning, quad, solve_ivp
from scipy.optimize import brentq

from solver_cases import P0, run_film, scene

from treadsim.outputs.run_output import crossing_time

MU, TAU_Y, A, U0 = 1.0, 160.0, 5e-3, 1e-4
"""Plastic viscosity (Pa s), yield stress (Pa), strip half-width (m), initial film (m)."""
H_STALL = TAU_Y * (2 * A) / (2 * P0)
BINGHAM = {"model": "herschel-bulkley", "consistency": MU, "flow_index": 1.0,
           "yield_stress": TAU_Y, "regularization": 1e-12}
HALF_STRIP = {"kind": "rectangle", "length": A, "width": 0.5e-3, "drained_sides": ["x+"]}


def _f(s):
    return (s - 1) ** 2 * (2 * s + 1) / s**2


def _J(e):
    """h / (2 h_stall) of the strip whose edge gradient is (1 + e) G_y."""
    with warnings.catch_warnings():  # quad's round-off notice at tiny e; the tests check the digits
        warnings.simplefilter("ignore", IntegrationWarning)
        tail = quad(lambda z: _f(1 + z) ** 2, 0.0, e, epsabs=0, epsrel=1e-10)[0]
    return (1 + e) / 2 - tail / (2 * _f(1 + e) ** 2)


def reference_strip(t_end: float):
    """h(t) (m) of the Bingham strip from the 1D reference, as a function of log t."""
    def rate(h):
        target = h / (2 * H_STALL)
        if target <= 0.5:
            return 0.0
        hi = 3 * (target - 0.5)
        while _J(hi) < target:
            hi *= 2
        e = brentq(lambda e: _J(e) - target, 1e-3 * (target - 0.5), hi, rtol=1e-14)
        return -(h**2 * TAU_Y / (12 * MU * A)) * _f(1 + e)

    sol = solve_ivp(lambda s, y: [math.exp(s) * rate(y[0])], [math.log(1e-6), math.log(t_end)],
                    [U0], method="LSODA", rtol=1e-11, atol=1e-20, dense_output=True)
    return lambda t: float(sol.sol(math.log(t))[0])


def centre_pressure(film, x, y):
    values = film.sample(np.array([[x, y, 0.0]]))
    return float(values[0])


@pytest.fixture(scope="module")
def strip_run():
    sc = scene(HALF_STRIP, fluid=BINGHAM, mesh_size=2.0, tol=1e-5, end=1e5)
    return run_film(sc)


def test_the_1d_reference_approaches_the_stall_algebraically():
    h = reference_strip(1e8)
    constant = 32 * MU * (2 * A) / (25 * TAU_Y)
    assert (h(1e8) - H_STALL) * 1e8 / constant == pytest.approx(1.0, abs=1e-4)
    assert (h(1e6) - H_STALL) * 1e6 / constant == pytest.approx(1.0, abs=1e-3)


@pytest.mark.slow
def test_a_bingham_strip_stalls_at_tau_y_w_over_2p0_with_2p0_at_its_centre(strip_run):
    film, levels, _ = strip_run
    assert levels[-1].u == pytest.approx(H_STALL, rel=2e-4)
    x0 = float(film.pad.mesh.geometry.x[:, 0].min())
    assert centre_pressure(film, x0, 0.25e-3) / P0 == pytest.approx(2.0, rel=1e-3)


@pytest.mark.slow
def test_the_strip_approaches_and_reaches_1_01_h_stall_as_the_1d_reference(strip_run):
    _, levels, _ = strip_run
    t = np.array([lv.t for lv in levels])
    u = np.array([lv.u for lv in levels])
    h = reference_strip(1e5)
    assert np.max(np.abs(u[1:] / np.array([h(x) for x in t[1:]]) - 1)) < 1e-3
    threshold = 1.01 * H_STALL
    stall_fe = crossing_time(t, np.log(u), math.log(threshold))
    stall_ref = brentq(lambda x: h(x) - threshold, 1e-3, 1e5, rtol=1e-12)
    assert stall_fe == pytest.approx(stall_ref, rel=5e-3)
    constant = 32 * MU * (2 * A) / (25 * TAU_Y)
    late = (u[-1] - H_STALL) * t[-1] / constant  # the algebraic approach, FE
    assert late == pytest.approx((h(1e5) - H_STALL) * 1e5 / constant, rel=1e-2)
    assert late == pytest.approx(1.0, abs=1e-2)


@pytest.mark.slow
def test_a_bingham_disc_stalls_at_2_tau_y_r_over_3p0_with_3p0_at_its_centre():
    """On an unstructured P1 mesh the stall film converges at first order (the discrete
    pressure under the constraint |grad p| <= G_y is a mesh-dependent distance function): the
    Richardson extrapolation of two meshes is the closed form."""
    R = 5e-3
    films, centres = [], []
    for mesh_size in (1.0, 0.5):
        sc = scene({"kind": "disc", "radius": R}, fluid=BINGHAM, mesh_size=mesh_size, end=1e5)
        film, levels, _ = run_film(sc)
        films.append(levels[-1].u)
        centres.append(centre_pressure(film, 0.0, 0.0) / P0)
    stall = 2 * TAU_Y * R / (3 * P0)
    assert films[1] == pytest.approx(stall, rel=0.02)
    assert 2 * films[1] - films[0] == pytest.approx(stall, rel=2e-3)
    assert centres[0] < centres[1] < 3.0
    assert centres[1] == pytest.approx(3.0, rel=0.06)


def test_newton_converges_near_yield():
    """A Herschel-Bulkley strip (n = 0.5) started at 1.02 h_stall: the whole film sits just
    above yield from the first step; every step converges and it stalls where the closed form
    says (the stall is independent of n)."""
    hb = BINGHAM | {"flow_index": 0.5, "consistency": 2.0}
    sc = scene(HALF_STRIP, fluid=hb, mesh_size=2.0, tol=1e-5, end=1e6)
    sc = dataclasses.replace(sc, load=dataclasses.replace(sc.load,
                                                          initial_separation=1.02 * H_STALL))
    film, levels, stats = run_film(sc)
    assert stats.rejected_solve == 0
    assert levels[-1].u == pytest.approx(H_STALL, rel=1e-3)
    assert H_STALL < levels[-1].u < 1.02 * H_STALL


@pytest.mark.parametrize("mesh_size", [2.0, 1.5])
def test_a_bingham_strip_from_block1s_scene_takes_its_first_step_and_stalls_as_the_sand_heap(
        mesh_size):
    """Block1's scene cut to 12 x 200 mm (drained all round, smooth), in a Bingham paste of
    10 Pa s and 300 Pa: at t0 = 1 us the film rows' pressure terms are ~1e-10 of the force
    row's entries in their columns, and MUMPS's threshold pivoting ran out of workspace
    (SNES reason -100 down to dt/t = 1e-9, at these two mesh sizes). Now the factor made
    after the first failure takes the matching (``options.AFTER_FAILED_FACTOR``) and the
    continuation solves the first step, the fluid carries p0 in every row, and the film
    stalls at the sand heap
    ``p = G_y d(x)`` of the rectangle: ``h_stall = 2 tau_y <d> / p0``,
    ``<d> = a/4 - a^2/(12 b)``, to the P1 mesh's 1.5 %."""
    from pathlib import Path

    from treadsim.fem import MPI
    from treadsim.run import run_scene
    from treadsim.scene import load_scene

    a, b, p0, tau_y = 12e-3, 200e-3, 0.16e6, 300.0
    sc = load_scene(Path(__file__).parents[1] / "studies/scenes/block1.toml", [
        'geometry.length="12 mm"', 'geometry.width="200 mm"', 'surface={model="smooth"}',
        'fluid={model="herschel-bulkley", consistency=10.0, flow_index=1.0, '
        'yield_stress=300.0}', "time.outputs=[]", "time.milestones=[]",
        f"numerics.mesh_size={mesh_size}"])
    s = run_scene(sc, None, MPI.COMM_WORLD, [], progress=False).series
    assert s["time_s"][1] == pytest.approx(1e-6 * math.exp(1e-2), rel=1e-12)
    assert s["fluid_pressure_pa"] == pytest.approx(np.full(len(s["time_s"]), p0), rel=1e-9)
    assert np.all(np.diff(s["separation_m"]) < 0)
    stall = 2 * tau_y * (a / 4 - a**2 / (12 * b)) / p0
    assert s["separation_m"][-1] == pytest.approx(stall, rel=0.015)


def test_after_a_failed_factorization_the_continuation_solves_with_the_blocks_options():
    """The same cut of Block1's scene (Persson contact, the default mesh): the first solve
    from rest, at the scene's gradient floor, overflows MUMPS's workspace; the continuation
    from the gradient scale converges only if the factor made afresh after PCReset reads the
    block's options (mat_mumps_icntl_14 = 1000) again. Before, they had been released after
    the failed solve: every later solve of the block ran on PETSc's defaults and failed too
    (reason -100). The step's fluid then carries p0 less the contact's share, to 1e-9."""
    from pathlib import Path

    from treadsim.fem import MPI
    from treadsim.geometry import build_pad
    from treadsim.problem import resolve
    from treadsim.scene import load_scene
    from treadsim.solvers.integrate import Stats
    from treadsim.solvers.structures import film_model, film_setting

    sc = load_scene(Path(__file__).parents[1] / "studies/scenes/block1.toml", [
        'geometry.length="12 mm"', 'geometry.width="200 mm"',
        'fluid={model="herschel-bulkley", consistency=10.0, flow_index=1.0, '
        'yield_stress=300.0}'])
    problem = resolve(sc)
    s = problem.scene
    pad = build_pad(s.geometry, s.numerics, MPI.COMM_WORLD)
    film = film_model(film_setting(s, problem.closures, problem.effects, pad, []),
                      problem.method, problem.block)
    u0, t0, a0 = s.load.initial_separation, s.time.start, 100.0
    film.initial_state(u0, t0, Stats())
    film.save()
    result = film.solve(t0 * math.exp(1 / a0), a0, -a0 * u0, u_scale=u0, u_guess=u0)
    assert result.converged, result
    contact = float(problem.closures.contact_pressure(np.array([film.separation]))[0])
    assert film.mean_block_pressure() + contact == pytest.approx(s.load.nominal_pressure,
                                                                 rel=1e-9)
    film.close()
