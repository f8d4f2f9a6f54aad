"""The film under the 3D elastic block (solvers/elastic_film.py): a 10 x 10 mm block, 6 mm thick
(a thick block: the Winkler layer is not enough), glycerol, exponential contact, 100 um film.

- the fixed point is the 3D body's: at the last level ``u - w[sigma]`` (the separation minus
  the body's own lower-face deflection, recomputed from the final stress) is one uniform plate
  position, to the coupling tolerance;
- the volume balance holds to 1e-6 (the film rows are the compliant layer's);
- ``effects.block = "elastic"`` plans under sliding, a free tilt and gap control
  (tests/test_elastic_sliding.py runs them) and is refused for nu = 0, one line, exit 2;
- serial against ``mpiexec -n 2``: the same time series, and the run's outputs (summary's
  ``elastic`` section, the face deflection in the fields).
"""

import json
import textwrap

import numpy as np
import pytest

from conftest import run_cli, serial_and_two_ranks, worst_rank_difference
from elastic_cases import ELASTIC_BOX
from treadsim.fem import MPI
from treadsim.geometry import build_pad
from treadsim.geometry.extrude import pad_body
from treadsim.problem import resolve
from treadsim.scene import scene_from_dict
from treadsim.solvers.elastic_film import ElasticFilm
from treadsim.solvers.integrate import Stats, integrate
from treadsim.solvers.stepping import StepControl

RAW = ELASTIC_BOX


@pytest.mark.slow
def test_the_coupled_state_is_the_bodys_deflection_and_conserves_volume():
    problem = resolve(scene_from_dict(RAW))
    s = problem.scene
    pad = build_pad(s.geometry, s.numerics, MPI.COMM_WORLD)
    body = pad_body(s.geometry, s.numerics, s.rubber.thickness, 3, MPI.COMM_WORLD)
    film = ElasticFilm(pad, body, problem.closures, s.fluid.viscosity, s.load.nominal_pressure,
                       s.rubber.youngs_modulus, s.rubber.poisson_ratio, s.rubber.thickness)
    rows = []
    integrate(film, s.load.initial_separation, s.time.start, s.time.end, [],
              StepControl(tolerance=s.numerics.time_tolerance),
              lambda level: rows.append(film.row(level)), Stats())
    u = film.separation_nodes.copy()
    w = film.face_deflection(film.normal_stress())
    plate = u - w
    owned = film.n_owned
    spread = film.comm.allreduce(float(np.ptp(plate[:owned])), op=MPI.MAX)
    mean_u = np.mean(u[:owned])
    deflection = film.comm.allreduce(float(np.ptp(w[:owned])), op=MPI.MAX)
    iterations, change = film.last_coupling
    print(f"plate position spread {spread:.3g} m against a deflection range {deflection:.3g} m "
          f"and mean u {mean_u:.3g} m; coupling: {film.coupling_iterations} iterations over "
          f"{len(rows) - 1} steps (max {film.max_coupling_iterations}); last {iterations} to "
          f"{change:.2g}; max volume balance error "
          f"{max(r['volume_balance_error'] for r in rows):.3g}")
    assert deflection > 0.5 * mean_u  # the body's deflection shapes the film: a real test
    assert spread < 1e-4 * deflection
    assert max(r["volume_balance_error"] for r in rows) < 1e-6


@pytest.mark.slow
def test_elastic_slides_in_plan_and_is_refused_for_nu_zero(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(_toml(RAW))
    assert run_cli("plan", scene).returncode == 0
    sliding = run_cli("plan", scene, "--set", "sliding.velocity=0.01", "--set",
                      "block.tilt=free", "--set", "load.mode=gap")
    assert sliding.returncode == 0, sliding.stderr
    assert "elastic block: its gap u(x) follows the pressure" in sliding.stdout
    incompressible_only = run_cli("plan", scene, "--set", "rubber.poisson_ratio=0")
    assert incompressible_only.returncode == 2
    assert "rubber.poisson_ratio" in incompressible_only.stderr


def _toml(raw: dict) -> str:
    lines = []
    for table, fields in raw.items():
        lines.append(f"[{table}]")
        for key, value in fields.items():
            lines.append(f"{key} = {json.dumps(value)}")
    return "\n".join(lines) + "\n"


SCRIPT = textwrap.dedent("""
    import sys
    from treadsim.fem import MPI
    from treadsim.run import run_scene
    from treadsim.scene import scene_from_dict
    raw = {raw!r}
    run_scene(scene_from_dict(raw), sys.argv[1], MPI.COMM_WORLD, [], progress=False)
""")


@pytest.mark.mpi
def test_serial_and_two_ranks_agree(tmp_path):
    short = RAW | {"time": {"start": "1e-6 s", "end": "1e-4 s", "outputs": ["1e-5 s"]}}
    raw = repr(short).replace("{", "{{").replace("}", "}}")
    one, two = serial_and_two_ranks(SCRIPT.replace("{raw!r}", raw), tmp_path, timeout=900)
    worst, key = worst_rank_difference(one, two)
    print(f"serial vs 2 ranks: worst relative difference {worst:.3g} ({key}) over "
          f"{len(one['time_s'])} rows")
    assert worst < 1e-6, key
    summary = json.loads((tmp_path / "n2" / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["mpi_ranks"] == 2
    assert summary["effects"]["block"]["choice"] == "elastic"
    assert summary["elastic"]["max_coupling_iterations"] >= 2
    assert summary["compliant"]["max_volume_balance_error"] < 1e-6
    assert (tmp_path / "n2" / "fields.bp").exists() or (tmp_path / "n2" / "fields.xdmf").exists()
