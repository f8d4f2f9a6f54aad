"""Scenes shared by the sliding tests and their serial-against-two-ranks runs: a rigid strip
with a shaped lower surface (full film, or cavitating) and a compliant strip that waits, then
slides; the steady free-tilt strip (``steady_pivoted_slider``). The oracles they are checked against are in ``pad_closed_forms`` and ``lubrication_1d``."""

import dataclasses

import numpy as np

import pad_closed_forms as cf
from compliant_cases import compliant_scene

from treadsim.fem import MPI  # noqa: F401 - import order (treadsim.fem)
from treadsim.geometry import build_pad
from treadsim.problem import resolve
from treadsim.run import run_scene
from treadsim.solvers.structures import film_model, film_setting
from treadsim.scene import scene_from_dict

ETA, U, W, WIDTH, P0 = 1.4, 1e-3, 0.025, 0.002, 0.16e6
"""Viscosity (Pa s), sliding speed (m/s), strip length along x and width (m), load (Pa)."""
CROWN_RADIUS, CROWN_GAP = 2.0, 2e-6
"""The crowned pad of the cavitation tests (m)."""
L = W
STRIP = {"kind": "rectangle", "length": "25 mm", "width": "5 mm", "drained_sides": ["x-", "x+"]}
"""The compliant strip's footprint."""


def strip_scene(shape, *, mode="gap", u=10e-6, mesh_size=2.0, eta=ETA, velocity=U,
                start=1.0, time=(1.5, 2.0), tol=1e-4, drained=("x-", "x+"), **sections):
    """A rigid smooth strip with a shaped lower surface, sliding at ``velocity`` from
    ``start``, full film (no cavitation); ``sections`` add tables (``block``, ``rubber``)."""
    return scene_from_dict(sections | {
        "geometry": {"kind": "rectangle", "length": W, "width": WIDTH,
                     "drained_sides": list(drained), "shape": shape},
        "surface": {"model": "smooth"}, "fluid": {"viscosity": eta},
        "load": {"mode": mode, "initial_separation": u, "nominal_pressure": P0},
        "sliding": {"velocity": velocity, "start": start},
        "effects": {"block": "rigid", "cavitation": "none"},
        "numerics": {"mesh_size": mesh_size, "time_tolerance": tol},
        "time": {"start": time[0], "end": time[1]}})


def cavitating_strip_scene(shape, u, p_cav, mesh_size, cavitation="mass-conserving", time=(1.5, 2.0)):
    """The held strip at gap ``u`` sliding at U from t = 1 s, cavitating at ``p_cav``."""
    return scene_from_dict({
        "geometry": {"kind": "rectangle", "length": W, "width": WIDTH,
                     "drained_sides": ["x-", "x+"], "shape": shape},
        "surface": {"model": "smooth"},
        "fluid": {"viscosity": ETA, "cavitation_pressure": p_cav},
        "load": {"mode": "gap", "initial_separation": u, "nominal_pressure": P0},
        "sliding": {"velocity": U, "start": 1.0},
        "effects": {"block": "rigid", "cavitation": cavitation},
        "numerics": {"mesh_size": mesh_size}, "time": {"start": time[0], "end": time[1]}})


def compliant_strip_run(outdir=None, velocity=U, start=1.0, duration=L / U, **sections):
    """The strip waiting ``start`` s, then sliding at ``velocity`` for ``duration`` s."""
    sc = compliant_scene(**({"geometry": STRIP,
                             "sliding": {"velocity": velocity, "start": start},
                             "effects": {"block": "compliant", "contact": "exponential"},
                             "time": {"start": 1e-6, "end": start + duration,
                                      "outputs": [start]},
                             "numerics": {"time_tolerance": 1e-3, "mesh_size": 2.0}}
                            | sections))
    return run_scene(sc, outdir, MPI.COMM_WORLD, [], progress=False)


NO_LEVER = 1e-7
"""rubber.thickness (m) at which the friction's moment is negligible (its smallest value)."""


def steady_pivoted_slider(pivot_fraction, lever, mesh_size, cavitation="none"):
    """The steady free-tilt strip pivoted at ``pivot_fraction`` of its length from the
    inlet, friction ``lever`` (m) below the plate, ``effects.cavitation`` (mass-conserving:
    at p_cav = 0): ``(xi = g1/g0, g0 m, film)``."""
    xi, g0 = cf.pivoted_slider(ETA, U, W, P0, pivot_fraction * W, lever)
    x_p = pivot_fraction * W
    rise = 1.3 * xi * g0 - g0  # a guess 30 % off the inlet gap
    state = np.array([g0 + rise * (W - x_p) / W, rise])
    sc = strip_scene({"kind": "flat"}, mode="force", u=state[0], mesh_size=mesh_size,
                     block={"tilt": "free", "pivot_offset": x_p - W / 2},
                     rubber={"thickness": lever})
    sc = dataclasses.replace(sc, effects=dataclasses.replace(sc.effects, cavitation=cavitation),
                             fluid=dataclasses.replace(sc.fluid, cavitation_pressure=0.0))
    problem = resolve(sc)
    s = problem.scene
    pad = build_pad(s.geometry, s.numerics, MPI.COMM_WORLD)
    film = film_model(film_setting(s, problem.closures, problem.effects, pad, []), problem.method,
                      problem.block)
    for a0 in 10.0 ** np.arange(2.0, -9.0, -1.0):
        result = film.solve(1.5, a0, -a0 * state, u_scale=state[0], u_guess=state)
        assert result.converged, (a0, result)
        state = film.state()
    u, rise = state
    inlet, outlet = u + rise * x_p / W, u - rise * (W - x_p) / W
    return inlet / outlet, outlet, film


def steady_row(sc, pad=None, t=1.5):
    """The sliding columns of the held block's film at time ``t`` > start (one solve)."""
    problem = resolve(sc)
    s = problem.scene
    pad = pad or build_pad(s.geometry, s.numerics, MPI.COMM_WORLD)
    film = film_model(film_setting(s, problem.closures, problem.effects, pad, []), problem.method,
                      problem.block)
    u = s.load.initial_separation
    result = film.solve(t, 1e3, -1e3 * u, u_scale=u, u_guess=u)
    assert result.converged, result
    return film.friction_row(t, 0.0, 0.0), film


def tilted_strip_scene(xi, mesh_size, **kw):
    """The tilted pad of ``xi = g1/g0`` at a rise of +-10 um (two compiled forms in all):
    ``u`` the smaller gap."""
    rise = 10e-6 if xi > 1 else -10e-6
    u = rise / (xi - 1) if xi > 1 else -rise * xi / (1 - xi)
    return strip_scene({"kind": "tilt", "rise": rise}, u=u, mesh_size=mesh_size, **kw), u, rise
