"""The transient systems' iterative solver (FGMRES, the real dofs' Schur complement, GAMG)
against MUMPS: the same time series, serial and under ``mpiexec -n 2``, with no hang."""

import json
import textwrap

import numpy as np
import pytest

from conftest import run_cli, run_python

from treadsim.solvers.options import NEWTON

SCRIPT = textwrap.dedent("""
    import json, sys
    sys.path.insert(0, {tests!r})
    from compliant_cases import compliant_scene
    from treadsim.fem import MPI
    from treadsim.run import run_scene
    from treadsim.scene import scene_from_dict

    RIGID = {{"geometry": {{"kind": "rectangle", "length": "10 mm", "width": "10 mm",
                           "drained_sides": ["x-", "x+"]}},
             "surface": {{"model": "exponential", "beta": 0.5, "u0": "0.1 um"}},
             "fluid": {{"viscosity": 1.4}},
             "load": {{"nominal_pressure": 1.6e5, "initial_separation": "100 um"}},
             "time": {{"end": 3.0}}, "effects": {{"block": "rigid"}},
             "numerics": {{"method": "full", "mesh_size": 0.5, "time_tolerance": 1e-3}}}}
    out = {{}}
    for solver in ("direct", "iterative"):
        numerics = {{"mesh_size": 1.0, "time_tolerance": 1e-3, "linear_solver": solver}}
        cases = {{"rigid": scene_from_dict(RIGID | {{"numerics": RIGID["numerics"]
                                                    | {{"linear_solver": solver}}}}),
                 "compliant": compliant_scene(time={{"start": 1e-9, "end": 1e-5}},
                                              numerics=numerics)}}
        for name, scene in cases.items():
            result = run_scene(scene, None, MPI.COMM_WORLD, [])
            s = result.summary
            out[f"{{name}}_{{solver}}"] = {{
                "time": result.series["time_s"].tolist(),
                "separation": result.series["separation_m"].tolist(),
                "solver": s["full" if name == "rigid" else "compliant"]["linear_solver"],
                "ksp": s["ksp_iterations"], "snes": s["snes_iterations"]}}
    if MPI.COMM_WORLD.rank == 0:
        print(json.dumps(out))
""")

AGREEMENT = 100 * NEWTON["snes_rtol"]
"""Both solvers stop Newton at the same scaled residual (``snes_rtol``, ``snes_atol``); the
series may differ by what that leaves in each step, over the steps: measured 1e-12 (rigid)
and 6e-11 (compliant layer) relative."""


def _runs(tmp_path, ranks: int) -> dict:
    script = tmp_path / "case.py"
    from pathlib import Path

    script.write_text(SCRIPT.format(tests=str(Path(__file__).parent)))
    proc = run_python(script, ranks=ranks, timeout=240)  # a hang fails here
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _agree(runs: dict) -> None:
    for name in ("rigid", "compliant"):
        direct, iterative = runs[f"{name}_direct"], runs[f"{name}_iterative"]
        assert direct["solver"] == "direct" and iterative["solver"] == "iterative"
        assert direct["time"] == iterative["time"], name  # the same accepted steps
        a, b = np.array(direct["separation"]), np.array(iterative["separation"])
        assert np.max(np.abs(a - b) / a) < AGREEMENT, name
        assert iterative["ksp"] > direct["ksp"]  # Krylov iterations against one LU each


@pytest.mark.mpi
def test_iterative_and_direct_series_agree_serial_and_on_two_ranks(tmp_path):
    serial, two = _runs(tmp_path, 1), _runs(tmp_path, 2)
    _agree(serial)
    _agree(two)
    for key in serial:  # and the two rank counts take the same steps to the same values
        assert serial[key]["time"] == two[key]["time"], key
        a, b = np.array(serial[key]["separation"]), np.array(two[key]["separation"])
        assert np.max(np.abs(a - b) / a) < AGREEMENT, key


def test_iterative_solver_with_cavitation_is_refused_in_one_line(tmp_path):
    out = tmp_path / "out"
    r = run_cli("run", "studies/scenes/block1_tilted_sliding.toml", "--set",
                "effects.cavitation=mass-conserving", "--set", "numerics.linear_solver=iterative",
                "-o", out, timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "numerics.linear_solver" in lines[0] and "'direct' or 'auto'" in lines[0], lines[0]
    assert not out.exists()
