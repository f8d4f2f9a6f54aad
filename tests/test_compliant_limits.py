"""The compliant block's limits against numbers: a stiff layer is the rigid block, and the
early central deflection of a stiff-ish layer is the Winkler deflection of the rigid pressure."""

import numpy as np
import pytest

from compliant_cases import H0, E, P0, rectangle_pad

from treadsim.fem import MPI  # noqa: F401 - import order (treadsim.fem)

ETA, U0, W = 1.4, 1e-4, 0.01


def smooth():
    from treadsim.physics.closures import Closures, NoContact, UnitFlowFactor

    return Closures("none", "none", contact=NoContact(), flow=UnitFlowFactor(), info={})


def compliant_film(pad, scale):
    from treadsim.solvers.compliant import CompliantFilm

    return CompliantFilm(pad, smooth(), ETA, P0, E, H0, modulus_scale=scale)


@pytest.mark.slow
def test_stiff_layer_is_the_rigid_block():
    """E_eff x 1e9 on a smooth strip: the mean separation at 19 output times matches the rigid
    solver on the same mesh to 1e-4 and eq. (10) to the mesh's accuracy."""
    from treadsim.solvers.integrate import integrate
    from treadsim.solvers.rigid import RigidFilm
    from treadsim.solvers.stepping import StepControl

    outputs = list(np.geomspace(1e-5, 1e4, 19))
    control = StepControl(tolerance=1e-6)
    rigid = RigidFilm(rectangle_pad(W, 0.2 * W, 16, 2), smooth(), ETA, P0, 1)
    rig = {}
    integrate(rigid, U0, 1e-6, 1e4, outputs, control,
              lambda lv: rig.__setitem__(lv.t, lv.u) if lv.output or lv.t == 1e4 else None)
    film = compliant_film(rectangle_pad(W, 0.2 * W, 16, 2), 1e9)
    comp = {}

    def on_step(lv):
        if lv.output or lv.t == 1e4:
            comp[lv.t] = film.block_means()["u"]
            lo, hi = film.extremes()
            assert hi / lo - 1 < 1e-5  # uniform: the rigid block

    integrate(film, U0, 1e-6, 1e4, outputs, control, on_step)
    t = np.array(sorted(rig))
    assert np.allclose(t, sorted(comp), rtol=1e-14)
    ur, uc = np.array([rig[k] for k in t]), np.array([comp[k] for k in t])
    diff = np.max(np.abs(uc / ur - 1))
    eq10 = (1 / U0**2 + 2 * t * P0 / (ETA * W**2)) ** -0.5
    print(f"stiff limit: max |u_compliant/u_rigid - 1| = {diff:.3g}, "
          f"vs eq. (10): {np.max(np.abs(uc / eq10 - 1)):.3g} (rigid {np.max(np.abs(ur / eq10 - 1)):.3g})")
    assert uc[-1] < 1e-2 * U0
    assert diff < 1e-4
    assert np.max(np.abs(uc / eq10 - 1)) < 1e-2  # P1 on 16 cells: <psi> off by ~1/n^2


def test_early_central_deflection_is_h0_p0_over_E_eff():
    """E_eff x 1e4 (deflection ~2e-4 of the film): once the layer has consolidated (t ~ 1e-3 s,
    before the film thins much), u(centre) - u(edge) = h0 p(centre) / E_eff with p the rigid
    pressure, p(centre) = p0 psi(centre) / <psi> = 1.5 p0 on a strip."""
    from treadsim.solvers.integrate import integrate
    from treadsim.solvers.stepping import StepControl

    film = compliant_film(rectangle_pad(W, 0.2 * W, 16, 2), 1e4)
    x = film.Vu.tabulate_dof_coordinates()[:, 0]
    seen = {}

    def on_step(lv):
        if lv.output:
            u = lv.u
            seen["centre"] = u[np.isclose(x, W / 2)].max(initial=-np.inf)
            seen["edge"] = u[np.isclose(x, 0.0)].max(initial=-np.inf)
            seen["mean"] = film.block_means()["u"]

    integrate(film, U0, 1e-9, 1e-3, [1e-3], StepControl(tolerance=1e-5), on_step)
    centre = MPI.COMM_WORLD.allreduce(seen["centre"], op=MPI.MAX)
    edge = MPI.COMM_WORLD.allreduce(seen["edge"], op=MPI.MAX)
    e_eff = film.blocks[0].effective_modulus
    expected = H0 * 1.5 * P0 / e_eff
    print(f"early deflection: {centre - edge:.6g} m, h0 p(0)/E_eff = {expected:.6g} m, "
          f"ratio - 1 = {(centre - edge) / expected - 1:.3g}, u mean {seen['mean']:.6g} m")
    assert seen["mean"] > 0.95 * U0
    assert (centre - edge) == pytest.approx(expected, rel=1e-2)


@pytest.mark.slow
def test_soft_layer_is_the_local_balance(tmp_path):
    """E_eff x 1e-4 (deflection ~0.8 m, far beyond the film): a regular case, the local balance
    becomes p + p_cont(u) = Lambda = p0 everywhere."""
    from compliant_cases import compliant_scene

    from treadsim.run import run_scene

    sc = compliant_scene(time={"start": 1e-9, "end": 1e4})
    summary = run_scene(sc, tmp_path, MPI.COMM_WORLD, [], modulus_scale=1e-4).summary
    assert summary["status"] == "completed"
    assert summary["compliant"]["max_volume_balance_error"] < 1e-6
    assert summary["compliant"]["final_plate_stress_pa"] == pytest.approx(P0, rel=1e-3)
    import csv

    with open(tmp_path / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    for r in rows[1:]:
        sigma = float(r["fluid_pressure_pa"]) + float(r["contact_pressure_pa"])
        assert sigma == pytest.approx(P0, rel=1e-6)
    print(f"soft limit: {summary['steps']} steps, final Lambda/p0 - 1 = "
          f"{summary['compliant']['final_plate_stress_pa'] / P0 - 1:.3g}")
