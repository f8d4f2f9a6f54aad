"""The 3D elastic block sliding (solvers/elastic_film.py, docs/elastic.md "Sliding"): a 10 x 10 mm
block, 6 mm of 5 MPa rubber, glycerol, the protocol's tile (Persson contact), 30 um film.

- under the friction's shear (contact coefficient 0.5) the leading edge presses down: its
  contact pressure rises against the trailing edge's, far beyond the Winkler layer's (same
  scene; its small asymmetry is the Couette flux's), which does not feel the friction at all
  (a held local layer: the same edges without friction);
- the lower face's tangential traction is the friction: its integral over the body's face is
  the reported ``friction_force_n`` (mu_c A p_cont + the film's drag);
- the volume balance holds to 1e-6 under sliding;
- a free plate (``block.tilt = "free"``) tilts its leading edge down once sliding starts, its
  moment about the pivot (from the nodal stresses) balancing the friction's ``T F_x``;
- closed form: a nearly rigid block (E = 500 MPa) held at 10 um over a smooth substrate (gap
  control) drags ``eta U A / h`` and carries no load;
- serial against ``mpiexec -n 2``: the same sliding time series.
"""

import textwrap

import numpy as np
import pytest

from conftest import serial_and_two_ranks, worst_rank_difference
from treadsim.fem import MPI
from treadsim.geometry import build_pad
from treadsim.geometry.extrude import pad_body
from treadsim.problem import resolve
from treadsim.run import _step_control
from treadsim.scene import scene_from_dict
from treadsim.solvers.compliant import CompliantFilm
from treadsim.solvers.elastic_film import ElasticFilm
from treadsim.solvers.integrate import Stats, integrate

RAW = {"geometry": {"kind": "rectangle", "length": "10 mm", "width": "10 mm",
                    "drained_sides": ["x-", "x+", "y-", "y+"]},
       "rubber": {"youngs_modulus": "5 MPa", "poisson_ratio": 0.5, "thickness": "6 mm"},
       "surface": {"model": "self-affine", "hurst": 0.8, "rms_height": "8 um",
                   "rms_slope": 0.5, "rolloff_wavenumber": "5e3 1/m"},
       "fluid": {"viscosity": "1.4 Pa*s"},
       "load": {"nominal_pressure": "0.16 MPa", "initial_separation": "30 um"},
       "sliding": {"velocity": "1 mm/s", "start": "2e-3 s"},
       "friction": {"contact_coefficient": 0.5},
       "time": {"start": "1e-3 s", "end": "6e-3 s", "outputs": []},
       "effects": {"block": "elastic"},
       "numerics": {"time_tolerance": 1e-2, "mesh_size": 2.0}}


def _run(raw: dict, block: str):
    problem = resolve(scene_from_dict(raw | {"effects": {"block": block}}))
    s = problem.scene
    pad = build_pad(s.geometry, s.numerics, MPI.COMM_WORLD)
    sliding = (s.sliding.velocity, s.sliding.start, s.friction.contact_coefficient)
    held = s.load.initial_separation if s.load.mode == "gap" else None
    if block == "elastic":
        body = pad_body(s.geometry, s.numerics, s.rubber.thickness, 3, MPI.COMM_WORLD)
        film = ElasticFilm(pad, body, problem.closures, s.fluid.viscosity,
                           s.load.nominal_pressure, s.rubber.youngs_modulus,
                           s.rubber.poisson_ratio, s.rubber.thickness, sliding=sliding,
                           held_separation=held)
    else:
        film = CompliantFilm(pad, problem.closures, s.fluid.viscosity, s.load.nominal_pressure,
                             s.rubber.youngs_modulus, s.rubber.thickness, sliding=sliding,
                             held_separation=held)
    rows = []
    integrate(film, s.load.initial_separation, s.time.start, s.time.end, [],
              _step_control(s, problem.effects), lambda level: rows.append(film.row(level)),
              Stats())
    return film, rows


def _edge_contact(film) -> tuple[float, float]:
    """Mean contact pressure (Pa, lumped) over the leading (x-) and trailing (x+) quarters."""
    x = film.Vu.tabulate_dof_coordinates()[: film.n_owned, 0]
    pc = film.closures.contact_pressure(film.separation_nodes[: film.n_owned])
    m = film.lumped_mass[: film.n_owned]
    lo = film.comm.allreduce(float(x.min()), op=MPI.MIN)
    hi = film.comm.allreduce(float(x.max()), op=MPI.MAX)
    quarter = 0.25 * (hi - lo)
    out = []
    for part in (x < lo + quarter, x > hi - quarter):
        sums = film.comm.allreduce(np.array([np.sum(m[part] * pc[part]), np.sum(m[part])]),
                                   op=MPI.SUM)
        out.append(sums[0] / sums[1])
    return tuple(out)


@pytest.mark.slow
def test_the_leading_edge_presses_down_under_friction_where_the_winkler_layer_cannot():
    elastic, rows = _run(RAW, "elastic")
    lead, trail = _edge_contact(elastic)
    winkler, _ = _run(RAW, "compliant")
    w_lead, w_trail = _edge_contact(winkler)
    frictionless = RAW | {"friction": {"contact_coefficient": 0.0}}
    w0_lead, w0_trail = _edge_contact(_run(frictionless, "compliant")[0])
    # the body's lower face carries the friction as its tangential traction
    face_shear = elastic.body.applied_shear_force()
    friction = rows[-1]["friction_force_n"]
    balance = max(r["volume_balance_error"] for r in rows)
    print(f"contact pressure, leading / trailing quarter: elastic {lead:.4g} / {trail:.4g} Pa, "
          f"Winkler {w_lead:.4g} / {w_trail:.4g} Pa; face shear {face_shear:.4g} N against "
          f"friction {friction:.4g} N; volume balance {balance:.2g}; coupling "
          f"{elastic.coupling_iterations} iterations over {len(rows) - 1} steps")
    assert lead > 1.5 * trail
    assert lead / trail > 1.3 * w_lead / w_trail
    # the held Winkler layer does not feel the friction at all
    assert (w_lead, w_trail) == pytest.approx((w0_lead, w0_trail), rel=1e-9)
    assert friction > 0.5 * 0.5 * rows[-1]["contact_pressure_pa"] * 1e-4  # the contact's share
    assert face_shear == pytest.approx(friction, rel=2e-2)
    assert balance < 1e-6


def test_a_stiff_block_held_over_a_smooth_substrate_drags_eta_u_a_over_h():
    h, eta, speed, area = 10e-6, 1.4, 1e-3, 1e-4
    raw = RAW | {"surface": {"model": "smooth"},
                 "rubber": {"youngs_modulus": "500 MPa", "poisson_ratio": 0.5,
                            "thickness": "6 mm"},
                 "load": {"mode": "gap", "nominal_pressure": "0.16 MPa",
                          "initial_separation": "10 um"}}
    film, rows = _run(raw, "elastic")
    last = rows[-1]
    closed = eta * speed * area / h
    print(f"drag {last['friction_force_n']:.6g} N against eta U A / h = {closed:.6g} N; "
          f"normal force {last['normal_force_n']:.3g} N; separation {last['separation_m']:.6g} m")
    assert last["sliding_distance_m"] > 0
    assert last["friction_force_n"] == pytest.approx(closed, rel=1e-3)
    assert abs(last["normal_force_n"]) < 1e-3 * 0.16e6 * area


@pytest.mark.slow
def test_a_free_plate_tilts_its_leading_edge_down_and_balances_the_friction_moment(tmp_path):
    raw = RAW | {"block": {"tilt": "free"},
                 "time": {"start": "1e-3 s", "end": "3e-3 s", "outputs": []}}
    problem = resolve(scene_from_dict(raw))
    s = problem.scene
    pad = build_pad(s.geometry, s.numerics, MPI.COMM_WORLD)
    body = pad_body(s.geometry, s.numerics, s.rubber.thickness, 3, MPI.COMM_WORLD)
    tilt = problem.effects["tilt"]["numbers"]
    pivot, length, lever = tilt["pivot_x_m"], tilt["plate_length_m"], tilt["lever_arm_m"]
    film = ElasticFilm(pad, body, problem.closures, s.fluid.viscosity, s.load.nominal_pressure,
                       s.rubber.youngs_modulus, s.rubber.poisson_ratio, s.rubber.thickness,
                       sliding=(s.sliding.velocity, s.sliding.start,
                                s.friction.contact_coefficient),
                       free_tilt=(pivot, length, lever), cavitation_pressure=None)
    rows = []
    integrate(film, s.load.initial_separation, s.time.start, s.time.end, [],
              _step_control(s, problem.effects), lambda level: rows.append(film.row(level)),
              Stats())
    before = [r["tilt_rad"] for r in rows if r["sliding_distance_m"] == 0][-1]
    after = rows[-1]["tilt_rad"]
    # the moment about the pivot, from the nodal fields (lumped), against T F_x
    x = film.Vu.tabulate_dof_coordinates()[: film.n_owned, 0]
    owned = slice(0, film.n_owned)
    stress = (film.p0 * film.P.x.array[owned]
              + film.closures.contact_pressure(film.separation_nodes[owned]))
    moment = film.comm.allreduce(float(np.sum(film.lumped_mass[owned] * (pivot - x) * stress)),
                                 op=MPI.SUM)
    arm = lever * rows[-1]["friction_force_n"]
    load = s.load.nominal_pressure * 1e-4 * length
    print(f"tilt {before:.3g} rad before sliding, {after:.3g} rad after; moment "
          f"{moment:.5g} N m against T F_x = {arm:.5g} N m")
    assert after < 0 and abs(after) > 10 * abs(before)
    assert moment == pytest.approx(arm, abs=1e-6 * load)
    assert max(r["volume_balance_error"] for r in rows) < 1e-6


SCRIPT = textwrap.dedent("""
    import sys
    from treadsim.fem import MPI
    from treadsim.run import run_scene
    from treadsim.scene import scene_from_dict
    raw = {raw!r}
    run_scene(scene_from_dict(raw), sys.argv[1], MPI.COMM_WORLD, [], progress=False)
""")


@pytest.mark.mpi
def test_serial_and_two_ranks_agree_while_sliding(tmp_path):
    short = RAW | {"time": {"start": "1e-3 s", "end": "3e-3 s", "outputs": []}}
    raw = repr(short).replace("{", "{{").replace("}", "}}")
    one, two = serial_and_two_ranks(SCRIPT.replace("{raw!r}", raw), tmp_path, timeout=900)
    worst, key = worst_rank_difference(one, two)
    print(f"serial vs 2 ranks: worst relative difference {worst:.3g} ({key}) over "
          f"{len(one['time_s'])} rows")
    assert np.nanmax(one["sliding_distance_m"]) > 0
    assert worst < 1e-6, key
