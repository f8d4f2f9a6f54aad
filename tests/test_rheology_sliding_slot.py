"""The coupled slot law under sliding (treadsim/physics/rheology.py ``sliding_slot``, the film's
``coupled_flux``) against a second method written here: shooting on the wall stress.

A slot of height h whose wall z = 0 moves at U (a vector in the plane) past the standing wall
z = h, under the in-plane pressure gradient G: the shear stress is ``tau(z) = tau_0 + G z``,
the shear rate follows from the constitutive law alone (``tau = tau_y + K gdot^n`` above yield,
parallel to tau; none below). Here the velocity ``u(z)`` and the flux ``q(z) = int_0^z u`` are
integrated as an ODE from ``u(0) = U`` (scipy's DOP853, not Gauss), and ``tau_0`` is shot on
until ``u(h) = 0`` (scipy's root): the flux is ``q(h)`` (no integration by parts), the drag on
the block ``-tau_0``. Last, a whole run: a Bingham strip that stalls while it waits and
squeezes on as a Newtonian film of viscosity mu_p once sliding yields the whole gap.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import root

from treadsim.fem import MPI
from treadsim.physics.rheology import FlowLaw, HerschelBulkley, Newtonian, PowerLaw, sliding_slot
from treadsim.run import run_scene
from treadsim.scene import load_scene, scene_from_dict

from conftest import SCENES

H = 10e-6
"""Gap, m."""


def shear_rate(law: FlowLaw, tau):
    """gdot (1/s, a 2-vector) at the shear stress ``tau`` (Pa), from the constitutive law."""
    size = float(np.hypot(*tau))
    excess = size - law.yield_stress
    if excess <= 0:
        return np.zeros(2)
    return np.asarray(tau) / size * (excess / law.consistency) ** (1.0 / law.flow_index)


def shoot(law, gradient, speed, wall):
    """``(u(h), q(h))`` of the profile that starts at ``u(0) = speed`` under the wall stress
    ``wall`` (Pa, 2-vector)."""
    def rhs(z, y):
        rate = shear_rate(law, wall + gradient * z)
        return [rate[0], rate[1], y[0], y[1]]

    sol = solve_ivp(rhs, [0.0, H], [speed[0], speed[1], 0.0, 0.0], method="DOP853",
                    rtol=1e-12, atol=1e-15 * (np.hypot(*speed) + 1e-3))
    return sol.y[:2, -1], sol.y[2:, -1]


def shot_flow(law, gradient, speed, guess):
    """``(tau_0, q)`` of the slot, shooting on tau_0 from ``guess`` until u(h) = 0."""
    gradient, speed = np.asarray(gradient, float), np.asarray(speed, float)
    scale = np.hypot(*speed)
    found = root(lambda t: shoot(law, gradient, speed, t)[0] / scale, guess, method="hybr",
                 options={"xtol": 1e-13})
    # the shot's own criterion, u(h) = 0, rather than hybr's success flag: near a plug the
    # integrated u(h) is smooth only to the ODE's tolerance, and scipy 1.18's hybr reports
    # "not making good progress" at a residual of 4e-13 U ("bingham across")
    assert np.max(np.abs(found.fun)) < 1e-10, found.message
    return found.x, shoot(law, gradient, speed, found.x)[1]


POWER_04 = PowerLaw(10.0, 0.4)
POWER_16 = PowerLaw(0.5, 1.6)
BINGHAM = HerschelBulkley(1.0, 1.0, 100.0)
HB = HerschelBulkley(8.0, 0.5, 30.0)
CASES = {  # law, G (Pa/m), U (m/s): along, against and across the sliding
    "n=0.4 along": (POWER_04, [1e7, 0.0], [1e-3, 0.0]),
    "n=0.4 against": (POWER_04, [-1e7, 0.0], [1e-3, 0.0]),
    "n=0.4 across": (POWER_04, [6e6, 8e6], [1e-3, 0.0]),
    "n=1.6 along": (POWER_16, [1e7, 0.0], [1e-3, 0.0]),
    "n=1.6 across": (POWER_16, [3e6, -9e6], [2e-3, 0.0]),
    "bingham plug": (BINGHAM, [3e7, 0.0], [1e-4, 0.0]),
    "bingham across": (BINGHAM, [2e7, 2e7], [1e-4, 0.0]),
    "bingham against": (BINGHAM, [-2e7, 3e7], [1e-3, 0.0]),
    "herschel-bulkley across": (HB, [1e7, -4e6], [5e-4, 2e-4]),
}


@pytest.mark.parametrize("name", CASES)
def test_coupled_flux_and_drag_are_the_shot_velocity_profile(name):
    law, gradient, speed = CASES[name]
    flow = sliding_slot(law, np.array([H]), np.array([gradient]), np.array([speed]))
    wall, flux = shot_flow(law, gradient, speed, 1.01 * flow.wall_stress[0] + 1.0)
    assert flow.flux[0] == pytest.approx(flux, rel=1e-7, abs=1e-7 * np.abs(flux).max())
    assert flow.wall_stress[0] == pytest.approx(wall, rel=1e-7, abs=1e-7 * np.abs(wall).max())


def test_sliding_yields_a_stalled_bingham_film():
    """G h / 2 = tau_y / 2: no pressure flow at rest. With mu_p U / h = tau_y > G h / 2 the
    whole gap shears one way: the flux is exactly U h / 2 - G h^3 / (12 mu_p) (the plug is
    gone) and the drag ``tau_y + mu_p U/h + G h / 2``; the shot profile agrees."""
    gradient, speed = np.array([0.5 * 2 * 100.0 / H, 0.0]), np.array([100.0 * H, 0.0])
    assert BINGHAM.slot_flux(H, gradient[0]) == 0.0
    wall, flux = shot_flow(BINGHAM, gradient, speed, [-250.0, 0.0])
    exact = speed[0] * H / 2 - gradient[0] * H**3 / 12
    assert flux[0] == pytest.approx(exact, rel=1e-9)
    flow = sliding_slot(BINGHAM, np.array([H]), gradient[None], speed[None])
    assert flow.flux[0, 0] == pytest.approx(exact, rel=1e-12)
    assert -flow.wall_stress[0, 0] == pytest.approx(100.0 + 100.0 + 50.0, rel=1e-12)
    assert -wall[0] == pytest.approx(250.0, rel=1e-9)
    # the pressure part of the decoupled flux is 0: sliding alone would leave it stalled
    assert flow.flux[0, 0] - speed[0] * H / 2 == pytest.approx(-gradient[0] * H**3 / 12,
                                                                rel=1e-12)


def test_a_newtonian_slot_is_poiseuille_plus_couette_to_round_off():
    law = Newtonian(1.4)
    gradient, speed = np.array([[1e7, 3e6], [-2e7, 0.0]]), np.array([[1e-3, 0.0], [2e-4, 1e-4]])
    flow = sliding_slot(law, np.full(2, H), gradient, speed)
    assert flow.flux == pytest.approx(speed * H / 2 - gradient * H**3 / (12 * 1.4), rel=1e-13)
    assert -flow.wall_stress == pytest.approx(1.4 * speed / H + gradient * H / 2, rel=1e-13)
    assert flow.flux_gradient == pytest.approx(np.broadcast_to(-np.eye(2) * H**3 / 16.8,
                                                               (2, 2, 2)), rel=1e-12, abs=1e-30)


@pytest.mark.parametrize("name", ["n=0.4 across", "n=1.6 across", "bingham across",
                                  "herschel-bulkley across"])
def test_the_derivatives_are_those_of_the_flux(name):
    """dq/dG, dq/dh, dtau_0/dG, dtau_0/dh (the film's exact Jacobian) against central
    differences of the law itself."""
    law, gradient, speed = CASES[name]
    G, U = np.array([gradient], float), np.array([speed], float)
    flow = sliding_slot(law, np.array([H]), G, U)
    for k in range(2):
        step = 1e-5 * np.hypot(*G[0])
        dG = np.zeros((1, 2))
        dG[0, k] = step
        up, down = (sliding_slot(law, np.array([H]), G + s * dG, U) for s in (1, -1))
        assert flow.flux_gradient[0, :, k] == pytest.approx(
            (up.flux - down.flux)[0] / (2 * step), rel=1e-5, abs=1e-5 * H**3)
        assert flow.stress_gradient[0, :, k] == pytest.approx(
            (up.wall_stress - down.wall_stress)[0] / (2 * step), rel=1e-5, abs=1e-5 * H)
    step = 1e-6 * H
    up, down = (sliding_slot(law, np.array([H + s * step]), G, U) for s in (1, -1))
    assert flow.flux_gap[0] == pytest.approx((up.flux - down.flux)[0] / (2 * step), rel=1e-5,
                                             abs=1e-5 * np.abs(U).max())
    assert flow.stress_gap[0] == pytest.approx(
        (up.wall_stress - down.wall_stress)[0] / (2 * step), rel=1e-5,
        abs=1e-5 * np.abs(flow.wall_stress).max() / H)


W, P0, MU, TAU_Y, SPEED, START = 10e-3, 1e4, 1.0, 100.0, 0.02, 50.0
"""The strip: width (m), p0 (Pa), mu_p (Pa s), tau_y (Pa), sliding speed (m/s), start (s)."""


def strip_scene(**sections):
    """The Bingham strip: w x 1 mm, drained at x = +-w/2, smooth, waits START s, slides 1 s."""
    raw = {"geometry": {"kind": "rectangle", "length": W, "width": 1e-3,
                        "drained_sides": ["x-", "x+"]},
           "surface": {"model": "smooth"},
           "fluid": {"model": "herschel-bulkley", "consistency": MU, "flow_index": 1.0,
                     "yield_stress": TAU_Y},
           "load": {"nominal_pressure": P0, "initial_separation": 100e-6},
           "sliding": {"velocity": SPEED, "start": START},
           "effects": {"block": "rigid"}, "numerics": {"mesh_size": 2.0},
           "time": {"start": 1e-2, "end": START + 1.0}}
    raw.update(sections)
    return scene_from_dict(raw)


def squeezed_as_newtonian(series, rel):
    """Check the strip's h(t) after START against the Newtonian closed form from h(START);
    return (h at START, h at the end), m."""
    t, h = np.array(series["time_s"]), np.array(series["separation_m"])
    waited = h[t <= START][-1]
    stall = TAU_Y * W / (2 * P0)
    assert stall < waited < 1.1 * stall
    assert SPEED * MU / waited > 1.5 * 3 * P0 / W * waited  # the whole gap yields
    after = t > START
    closed = (1 / waited**2 + 2 * P0 * (t[after] - START) / (MU * W**2)) ** -0.5
    assert h[after] == pytest.approx(closed, rel=rel)
    assert h[-1] < 0.85 * waited
    return waited, h[-1]


@pytest.mark.slow
def test_sliding_squeezes_a_stalled_bingham_strip_as_a_newtonian_one():
    """A rigid flat strip drained at x = +-w/2 stalls near ``h_stall = tau_y w / (2 p0)`` = 50 um
    while it waits. Sliding at U with ``mu_p U / h`` above the pressure flow's largest wall
    stress ``(6 p0 / w) h / 2`` yields the whole gap, the film is Newtonian at mu_p with the
    Couette flux added: ``dh/dt = -h^3 p0 / (mu_p w^2)`` from the height at the start, and the
    friction ``(tau_y + mu_p U / h) A`` (the pressure's share integrates to zero). The
    decoupled flux would have kept it stalled."""
    result = run_scene(strip_scene(), None, MPI.COMM_WORLD, [], progress=False)
    assert result.summary["effects"]["sliding"]["choice"] == "couette"
    _, end = squeezed_as_newtonian(result.series, rel=1e-3)
    area = W * 1e-3
    assert result.series["friction_force_n"][-1] == pytest.approx(
        (TAU_Y + MU * SPEED / end) * area, rel=1e-6)


@pytest.mark.slow
def test_the_compliant_layer_takes_the_coupled_law_and_is_the_rigid_strip_when_stiff():
    """The compliant layer's rows take the same coupled term (at their vertex quadrature):
    with its moduli scaled by 1e6 the sliding strip squeezes as the rigid closed form."""
    sc = strip_scene(effects={"block": "compliant"},
                     rubber={"youngs_modulus": 5e6, "thickness": 6e-3})
    result = run_scene(sc, None, MPI.COMM_WORLD, [], progress=False, modulus_scale=1e6)
    assert result.summary["effects"]["block"]["choice"] == "compliant"
    squeezed_as_newtonian(result.series, rel=3e-3)


@pytest.mark.slow
def test_a_stalled_paste_on_the_compliant_layer_drags_as_its_plane_couette_flow():
    """Block1 (25 x 50 mm) on the compliant layer in a 3 kPa paste: the wait leaves a stalled
    film of ~76 um, pressed into contact at the drained edges, where the gap spans decades in
    a cell. Once sliding the film's drag (the friction less the asperities' c p_cont A) is that
    of the paste sheared at the mean gap u, ``(tau_y + K (U/u)^n) A``, to 20 % (the pressure
    flow's wall stress integrates to nearly zero). The gap at the cells' centroids gave -16 N
    against the law's +3.4 N here: a negative friction."""
    from conftest import SCENES
    from treadsim.scene import load_scene

    tau_y, K, n, U, c, area = 3000.0, 10.0, 0.4, 1e-3, 0.5, 25e-3 * 50e-3
    sc = load_scene(SCENES / "protocol_block4.toml", [
        'effects.block="compliant"', 'fluid.model="herschel-bulkley"',
        f"fluid.yield_stress={tau_y}", f"fluid.consistency={K}", f"fluid.flow_index={n}",
        "numerics.mesh_size=2.0", "geometry.count=1", 'geometry.length="25 mm"',
        "time.end=10.2", "time.outputs=[]"])
    s = run_scene(sc, None, MPI.COMM_WORLD, [], progress=False).series
    sliding = np.array(s["time_s"]) > 10.0
    drag = (np.array(s["friction_force_n"]) - c * area * np.array(s["contact_pressure_pa"]))
    u = np.array(s["separation_m"])
    assert sliding.sum() >= 3 and u[sliding].min() > 50e-6  # stalled thick: the hard case
    assert drag[sliding] == pytest.approx((tau_y + K * (U / u[sliding]) ** n) * area, rel=0.2)


@pytest.mark.slow
def test_a_stiff_mud_on_a_compliant_block_solves_every_sliding_step():
    """One 6.25 mm block of the mud fit's hard case (studies/sliding_mud_fit.toml: compliant,
    tau_y = 300 Pa, K = 1 Pa s^n, n = 0.4), 10 s of waiting, then 0.6 s of sliding: where the
    plug switches walls the law turns sharply across a cell. Every row is a solution: the
    normal force is p0 A_blocks (force control) and the volume closes. Before the law was
    taken at the vertices (``SlidingSlot``) and a stalled solve was refused
    (``blocks.stalled``), Newton failed at t = 10.3 s and PETSc's step test passed its guess."""
    sc = load_scene(SCENES / "protocol_block4.toml", [
        'effects.block="compliant"', 'fluid.model="herschel-bulkley"',
        'fluid.yield_stress="300 Pa"', "fluid.consistency=1.0", "fluid.flow_index=0.4",
        "geometry.count=1", "numerics.mesh_size=2.0", 'time.end="10.6 s"'])
    result = run_scene(sc, None, MPI.COMM_WORLD, [], progress=False)
    s = result.series
    assert s["time_s"][-1] == pytest.approx(10.6, rel=1e-12)
    assert sum(t > 10.0 for t in s["time_s"]) > 10  # the sliding steps
    load = 0.16e6 * 6.25e-3 * 50e-3  # p0 A_blocks, N
    assert np.max(np.abs(np.array(s["normal_force_n"]) / load - 1.0)) < 1e-6
    assert max(s["volume_balance_error"]) < 1e-8
