"""The elastic block's outputs (docs/outputs.md, docs/elastic.md): ``body.bp``, the 3D body's P2
displacement at the output times (VTX), and ``centre_line.csv``, the film's separation and the
lower face's deflection along the centre line.

Read back with the ADIOS2 Python reader (the file, not the run's objects), and checked against
the film's own output: the body's lower face (z = 0) at the footprint's centre, interpolated from
its P2 nodes, has the vertical displacement of the film's ``face_deflection`` (fields.bp, P1 on
the non-matching film mesh) interpolated from the film's nodes, to interpolation accuracy; the
top face (bonded to the held plate) does not move; along the centre line ``u - w`` is the one
plate position (the coupling's fixed point, ``u = Z + w[sigma]``).
"""

import csv
import json

import numpy as np
import pytest
from scipy.interpolate import griddata

from elastic_cases import ELASTIC_BOX

from treadsim.fem import MPI, dolfinx
from treadsim.run import run_scene
from treadsim.scene import scene_from_dict

OUTPUT_TIMES = (1e-5, 1e-4)
RAW = ELASTIC_BOX | {"time": {"start": "1e-6 s", "end": "1e-4 s",
                              "outputs": [f"{t:g} s" for t in OUTPUT_TIMES]}}
"""tests/elastic_cases.py's block, squeezed for 1e-6 to 1e-4 s."""


def _last_step(path, name: str):
    """(steps, time s, node coordinates (n, 3) m, values) of the last step of ``name`` in a
    VTX file."""
    adios2 = pytest.importorskip("adios2", reason="the ADIOS2 Python reader: pip's test extra "
                                 "installs it (pyproject.toml); Debian's image has none")
    with adios2.FileReader(str(path)) as f:
        steps = int(f.available_variables()["step"]["AvailableStepsCount"])
        pick = [steps - 1, 1]
        t = float(np.ravel(f.read("step", step_selection=pick))[0])
        x = f.read("geometry", step_selection=pick).reshape(-1, 3)
        values = f.read(name, step_selection=pick)
    return steps, t, x, values


@pytest.fixture(scope="module")
def elastic_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("elastic") / "run"
    run_scene(scene_from_dict(RAW), out, MPI.COMM_WORLD, [], progress=False)
    return out


@pytest.mark.skipif(not dolfinx.has_adios2, reason="VTX needs dolfinx built with ADIOS2")
@pytest.mark.slow
def test_body_snapshots_hold_the_p2_displacement_whose_lower_face_is_the_films_deflection(
        elastic_run):
    summary = json.loads((elastic_run / "summary.json").read_text())
    assert summary["elastic"]["body_fields"] == "body.bp"
    steps, t, x, d = _last_step(elastic_run / "body.bp", "displacement")
    d = d.reshape(-1, 3)
    assert steps == len(OUTPUT_TIMES) and t == pytest.approx(OUTPUT_TIMES[-1])
    h0 = 6e-3
    assert x[:, 2].max() == pytest.approx(h0)
    assert np.abs(d[np.isclose(x[:, 2], h0)]).max() == 0.0  # the plate is held: relative motion
    lower = np.isclose(x[:, 2], 0.0, atol=1e-9 * h0)
    centre = 0.5 * (x.min(axis=0) + x.max(axis=0))[None, :2]
    w_body = float(griddata(x[lower, :2], d[lower, 2], centre, method="cubic")[0])
    _, t_film, x_film, w = _last_step(elastic_run / "fields.bp", "face_deflection")
    assert t_film == pytest.approx(t)
    w_film = float(griddata(x_film[:, :2], np.ravel(w), centre, method="cubic")[0])
    spread = float(np.ptp(d[lower, 2]))
    print(f"centre deflection: body {w_body:.6g} m, film {w_film:.6g} m "
          f"(relative {w_film / w_body - 1:.2g}); face range {spread:.3g} m")
    assert w_body > 0.1 * spread > 0  # the face is pushed up and not uniformly: a real test
    assert w_film == pytest.approx(w_body, rel=1e-2)


@pytest.mark.slow
def test_centre_line_csv_has_the_deflection_beside_the_separation(elastic_run):
    with open(elastic_run / "centre_line.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["time_s", "x_m", "separation_m", "face_deflection_m"]
    last_time = max(float(r["time_s"]) for r in rows)
    assert last_time == pytest.approx(OUTPUT_TIMES[-1])
    last = [r for r in rows if float(r["time_s"]) == last_time]
    u = np.array([float(r["separation_m"]) for r in last])
    w = np.array([float(r["face_deflection_m"]) for r in last])
    plate = u - w
    print(f"{len(last)} points: w from {w.min():.3g} to {w.max():.3g} m, "
          f"u - w spread {np.ptp(plate):.3g} m")
    assert np.ptp(w) > 0.1 * np.mean(u)
    assert np.ptp(plate) < 1e-4 * np.ptp(w)
