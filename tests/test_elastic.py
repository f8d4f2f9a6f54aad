"""The 3D elastic block (solvers/elastic.py) against the thin-layer closed forms of
docs/elastic.md: a bonded disc, R/h0 = 8, incompressible (nu = 0.5), Taylor-Hood P2-P1.

- lower face pushed by a lubricated flat (uniform compression, no shear): the mean stress is the
  Winkler layer's E_eff = E (1 + <psi>/h0^2), <psi> = R^2/8 from treadsim's kinds registry;
- lower face bonded: Gent's E_c = E (1 + 2 S^2), S = R / (2 h0);
- plate tilted by theta over a bonded lower face: M = (E I theta / h0) (1 + R^2 / (6 h0^2)),
  I = pi R^4 / 4 (the same lubrication theory with delta = theta x);
- plate sheared by dx: F = G A dx / h0;
- lower face under a uniform pressure (traction, no shear): the mean compression is the thin
  layer's edge response, (p h0 / E) 2 (h0/R) I1(R/h0) / I0(R/h0): twice the Winkler layer's
  uniform p h0 / E_eff, and all of it near the rim (docs/elastic.md);
- iterative (MINRES + AMG) against direct, serial against mpiexec -n 2.
"""

import json
import math
import textwrap

import numpy as np
import pytest
from scipy.special import i0e, i1e

from conftest import run_python
from treadsim.fem import MPI
from treadsim.geometry.extrude import footprint_body
from treadsim.geometry.kinds import kind_of
from treadsim.scene import Geometry
from treadsim.solvers.elastic import ElasticBlock

R, H0, E = 8e-3, 1e-3, 5e6
"""Disc radius, thickness (m) and Young's modulus (Pa): R/h0 = 8."""
CELL, LAYERS = 0.7e-3, 3


@pytest.fixture(scope="module")
def disc():
    return footprint_body("disc", (R,), H0, CELL, LAYERS, MPI.COMM_WORLD)


@pytest.fixture(scope="module")
def bonded(disc):
    return ElasticBlock(disc, E, 0.5, lower="bonded")


@pytest.mark.slow
def test_lubricated_compression_matches_the_winkler_modulus(disc):
    block = ElasticBlock(disc, E, 0.5, lower="frictionless")
    delta = 1e-6
    block.set_lower_motion(delta)
    assert block.solve().reason > 0
    _, force = block.lower_reaction()
    modulus = force / disc.footprint_area * H0 / delta
    mean_psi = kind_of("disc").mean_psi(Geometry(kind="disc", radius=R))
    winkler = E * (1.0 + mean_psi / H0**2)
    print(f"lubricated: E_c / E = {modulus / E:.4f}, Winkler {winkler / E:.4f}, "
          f"ratio {modulus / winkler:.4f}, dofs {block.dofs}")
    assert mean_psi == pytest.approx(R**2 / 8, rel=1e-12)
    assert abs(modulus / winkler - 1.0) < 0.03
    plate = block.plate_reaction()
    assert plate[1] == pytest.approx(-force, rel=1e-8)  # the plate carries the same load


@pytest.mark.slow
def test_bonded_compression_matches_gent(disc, bonded):
    delta = 1e-6
    bonded.set_plate()
    bonded.set_lower_motion(delta)
    assert bonded.solve().reason > 0
    _, force = bonded.lower_reaction()
    modulus = force / disc.footprint_area * H0 / delta
    shape_factor = R / (2 * H0)
    gent = E * (1.0 + 2.0 * shape_factor**2)
    print(f"bonded: E_c / E = {modulus / E:.4f}, Gent {gent / E:.4f}, ratio {modulus / gent:.4f}")
    assert abs(modulus / gent - 1.0) < 0.03


@pytest.mark.slow
def test_bonded_tilt_and_shear_match_the_layer_estimates(disc, bonded):
    bonded.set_lower_motion(0.0)
    theta = 1e-4
    bonded.set_plate(theta=theta)
    assert bonded.solve().reason > 0
    fx_tilt, _, moment = bonded.plate_reaction()
    inertia = math.pi * R**4 / 4
    tilt_estimate = E * inertia * theta / H0 * (1.0 + R**2 / (6 * H0**2))
    dx = 1e-6
    bonded.set_plate(x=dx)
    assert bonded.solve().reason > 0
    force, _, moment_shear = bonded.plate_reaction()
    shear_estimate = E / 3 * disc.footprint_area * dx / H0
    print(f"tilt: M / estimate {moment / tilt_estimate:.4f}; "
          f"shear: F / estimate {force / shear_estimate:.4f}; coupling "
          f"{fx_tilt / theta:.4g} vs {moment_shear / dx:.4g} N")
    assert abs(moment / tilt_estimate - 1.0) < 0.03
    assert abs(force / shear_estimate - 1.0) < 0.03
    # Betti: the tilt's shear force per radian equals the shear's moment per metre
    assert fx_tilt / theta == pytest.approx(moment_shear / dx, rel=1e-6)


@pytest.mark.slow
def test_uniform_pressure_compresses_only_the_edges(disc):
    block = ElasticBlock(disc, E, 0.5, lower="traction")
    pressure = 1e4
    block.sigma_n.x.array[:] = pressure
    assert block.solve().reason > 0
    mean = block.mean_lower_displacement()
    ratio = R / H0
    edge_layer = pressure * H0 / E * 2.0 / ratio * i1e(ratio) / i0e(ratio)
    winkler = pressure * H0 / (E * (1.0 + ratio**2 / 8))
    print(f"uniform pressure: mean compression {mean:.4g} m, edge-layer closed form "
          f"{edge_layer:.4g} m (ratio {mean / edge_layer:.3f}), Winkler {winkler:.4g} m")
    assert abs(mean / edge_layer - 1.0) < 0.15
    assert mean > 1.5 * winkler
    _, fz, _ = block.plate_reaction()
    assert fz == pytest.approx(-pressure * disc.footprint_area, rel=1e-8)


SCRIPT = textwrap.dedent("""
    import json, sys
    from treadsim.fem import MPI
    from treadsim.geometry.extrude import footprint_body
    from treadsim.solvers.elastic import ElasticBlock
    body = footprint_body("disc", (4e-3,), 1e-3, 1e-3, 2, MPI.COMM_WORLD)
    out = {}
    for solver in ("direct", "iterative"):
        block = ElasticBlock(body, 5e6, 0.5, lower="bonded", solver=solver,
                             petsc_options={"ksp_rtol": 1e-12} if solver == "iterative" else {})
        block.set_plate(theta=1e-4)
        block.set_lower_motion(1e-6)
        solve = block.solve()
        out[solver] = list(block.plate_reaction()) + [block.lower_reaction()[1],
                                                      solve.iterations, solve.reason]
    out["dofs"] = block.dofs
    if MPI.COMM_WORLD.rank == 0:
        print(json.dumps(out))
""")


@pytest.mark.mpi
def test_iterative_direct_serial_and_two_ranks_agree(tmp_path):
    script = tmp_path / "elastic_case.py"
    script.write_text(SCRIPT)
    runs = {}
    for ranks in (1, 2):
        done = run_python(script, ranks=ranks, timeout=300)
        assert done.returncode == 0, done.stderr[-2000:]
        runs[ranks] = json.loads(done.stdout.strip().splitlines()[-1])
    for ranks, out in runs.items():
        direct, iterative = np.array(out["direct"][:4]), np.array(out["iterative"][:4])
        scale = np.abs(direct).max()
        assert np.abs(iterative - direct).max() < 1e-7 * scale, (ranks, direct, iterative)
        assert out["iterative"][5] > 0 and 0 < out["iterative"][4] < 300
    one, two = np.array(runs[1]["direct"][:4]), np.array(runs[2]["direct"][:4])
    assert np.abs(two - one).max() < 1e-9 * np.abs(one).max()
    print(f"dofs {runs[1]['dofs']}: MINRES iterations serial {runs[1]['iterative'][4]}, "
          f"2 ranks {runs[2]['iterative'][4]}")
