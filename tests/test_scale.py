"""Solvers and meshes at scale: CG + GAMG against MUMPS for the resistance table, the mesh
cache and an already written mesh as a run's input (docs/solver.md, docs/geometry.md)."""

import csv

import numpy as np
import pytest

from conftest import SCENES, run_cli

GROOVES = ["numerics.mesh_size=4"]  # 25,000 triangles, 13,000 P1 dofs, three resolved depths


def _pad(scene):
    from treadsim.fem import MPI
    from treadsim.geometry import build_pad

    return build_pad(scene.geometry, scene.numerics, MPI.COMM_WORLD)


@pytest.mark.slow
def test_iterative_and_direct_tables_agree_to_the_table_tolerance(tmp_path, monkeypatch):
    """The CG + GAMG table (warm starts, ksp_rtol from the tolerance) and the MUMPS table of
    a pad with resolved channels (conductance contrasts up to 1e17 at 1 nm) give the same G
    at every point either tabulated, to ``table_tolerance``; the KSP's own share is far below
    it at the points both solved."""
    from treadsim.scene import load_scene
    from treadsim.solvers.options import KSP_SHARE
    from treadsim.solvers.reduced import ResistanceTable

    monkeypatch.setenv("TREADSIM_MESH_CACHE", str(tmp_path))
    scene = load_scene(SCENES / "grooves3.toml", GROOVES)
    pad = _pad(scene)
    tolerance = 1e-3
    tables = {}
    for choice in ("direct", "iterative"):
        t = ResistanceTable(pad, 1, linear_solver=choice, tolerance=tolerance)
        t.build(1e-9, 1e-5, tolerance, 60)
        tables[choice] = t
    direct, iterative = tables["direct"], tables["iterative"]
    assert direct.linear_solver == "direct" and iterative.linear_solver == "iterative"
    assert iterative._problem.solver.getType() == "cg"
    assert iterative._problem.solver.getPC().getType() == "gamg"
    assert iterative.ksp_iterations > iterative.solves  # it iterated; MUMPS: one per solve
    assert direct.ksp_iterations == direct.solves
    us = np.union1d(direct.u_table, iterative.u_table)
    mids = np.sqrt(us[:-1] * us[1:])
    for u in np.concatenate([us, mids]):
        assert abs(iterative(u)[0] / direct(u)[0] - 1) <= tolerance, u
    both = np.intersect1d(direct.u_table, iterative.u_table)
    assert len(both) >= 5
    gd = direct.G_table[np.isin(direct.u_table, both)]
    gi = iterative.G_table[np.isin(iterative.u_table, both)]
    assert np.max(np.abs(gi / gd - 1)) <= KSP_SHARE * tolerance
    # G changes threefold over the range: the comparison is not of a constant
    assert direct.G_table.max() / direct.G_table.min() > 3


def _series(folder):
    with open(folder / "timeseries.csv") as f:
        return f.read()


def _entries(cache):
    """The cache's entries (folders ``pad-KEY``); asserts no temporary folder is left."""
    assert not list(cache.glob(".*"))
    entries = sorted(cache.glob("pad-*"))
    for e in entries:
        assert sorted(p.name for p in e.iterdir()) == ["pad.h5", "pad.json", "pad.msh",
                                                        "pad.xdmf"]
    return entries


@pytest.mark.slow
def test_mesh_cache_hit_gives_identical_results_and_a_viscosity_sweep_meshes_once(
        tmp_path, monkeypatch):
    """A second run of the same pad, at another viscosity, reads the cached dolfinx mesh
    (summary says ``cache``) and gives the same time series, to the byte, as the run that
    meshed; a different mesh size is a new entry."""
    import json

    import treadsim
    from treadsim.scene import load_scene

    cache = tmp_path / "cache"
    monkeypatch.setenv("TREADSIM_MESH_CACHE", str(cache))
    scene = SCENES / "block4.toml"
    first = treadsim.run(load_scene(scene, ["fluid.viscosity=2"]), tmp_path / "a")
    again = treadsim.run(load_scene(scene, ["fluid.viscosity=2"]), tmp_path / "b")
    other = treadsim.run(load_scene(scene, ["fluid.viscosity=0.5"]), tmp_path / "c")
    assert first.summary["mesh"]["source"] == "meshed"
    assert again.summary["mesh"]["source"] == "cache"
    assert other.summary["mesh"]["source"] == "cache"
    assert _series(tmp_path / "a") == _series(tmp_path / "b")
    assert len(_entries(cache)) == 1
    # the viscosity only rescales time (eta enters as eta / G): same mesh, times x 0.25
    np.testing.assert_allclose(other.series["separation_m"][1:5],
                               np.interp(other.series["time_s"][1:5] * 4,
                                         first.series["time_s"], first.series["separation_m"]),
                               rtol=1e-3)
    finer = treadsim.run(load_scene(scene, ["numerics.mesh_size=0.9"]), tmp_path / "d")
    assert finer.summary["mesh"]["source"] == "meshed"
    assert len(_entries(cache)) == 2
    assert json.loads((tmp_path / "d" / "summary.json").read_text())["mesh"]["elements"] > \
        first.summary["mesh"]["elements"]


@pytest.mark.mpi
def test_a_mesh_cache_hit_on_two_ranks_gives_the_run_that_meshed(tmp_path, monkeypatch):
    """Under ``mpiexec -n 2`` the run that meshes (rank 0) and the run that reads the cached
    mesh (each rank its share) give the same time series, to the byte; the one-rank hit of the
    same entry agrees to rounding."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("TREADSIM_MESH_CACHE", str(cache))
    done = [run_cli("-q", "run", SCENES / "block4.toml", "-o", tmp_path / name, ranks=2)
            for name in ("a", "b")]
    serial = run_cli("-q", "run", SCENES / "block4.toml", "-o", tmp_path / "c")
    assert all(d.returncode == 0 for d in [*done, serial]), [d.stderr for d in done]
    import json

    sources = [json.loads((tmp_path / n / "summary.json").read_text())["mesh"]["source"]
               for n in "abc"]
    assert sources == ["meshed", "cache", "cache"]
    assert _series(tmp_path / "a") == _series(tmp_path / "b")
    assert len(_entries(cache)) == 1
    rows = [list(csv.DictReader(open(tmp_path / n / "timeseries.csv"))) for n in "ac"]
    assert len(rows[0]) == len(rows[1])
    for a, c in zip(*rows):
        assert float(a["separation_m"]) == pytest.approx(float(c["separation_m"]), rel=1e-12)


def test_the_cache_key_holds_what_is_meshed():
    """A homogenized and an absent nano-channel level mesh the same pad (one key, so the frog
    pad study meshes once); resolving a level or another mesh size is another key."""
    from treadsim.geometry.cache import mesh_key
    from treadsim.scene import load_scene

    def key(*sets):
        scene = load_scene(SCENES / "frogpad_sector.toml", list(sets))
        return mesh_key(scene.geometry, scene.numerics)

    homogenized = key()
    assert key('geometry.levels[2].treatment="absent"') == homogenized
    assert key('geometry.levels[1].treatment="absent"') != homogenized
    assert key("numerics.mesh_size=2") != homogenized
    assert key('geometry.sector_angle="30 deg"') != homogenized


@pytest.mark.slow
def test_a_written_msh_or_xdmf_is_the_input_of_a_run(tmp_path, monkeypatch):
    """``treadsim mesh`` writes pad.msh and pad.xdmf; a run with ``geometry.mesh_file`` = either
    gives the same time series as the run that meshes; a file without the pad's groups (or
    with a tag no group has) is refused with one line naming the field, exit 2."""
    import json

    monkeypatch.setenv("TREADSIM_MESH_CACHE", "off")
    scene = SCENES / "block4.toml"
    done = run_cli("mesh", scene, "-o", tmp_path / "mesh", "--format", "msh,xdmf")
    assert done.returncode == 0, done.stderr
    meshed = run_cli("run", scene, "-o", tmp_path / "a")
    assert meshed.returncode == 0, meshed.stderr
    rows_a = list(csv.DictReader(open(tmp_path / "a" / "timeseries.csv")))
    for name in ("pad.msh", "pad.xdmf"):
        out = tmp_path / name
        given = run_cli("run", scene, "-o", out, "--set",
                        f"geometry.mesh_file='{tmp_path / 'mesh' / name}'")
        assert given.returncode == 0, given.stderr
        rows_b = list(csv.DictReader(open(out / "timeseries.csv")))
        assert len(rows_a) == len(rows_b)
        for a, b in zip(rows_a, rows_b):
            assert float(a["separation_m"]) == pytest.approx(float(b["separation_m"]), rel=1e-12)
        summary = json.loads((out / "summary.json").read_text())
        assert summary["mesh"]["source"] == "file"
        assert summary["mesh"]["elements"] == json.loads(
            (tmp_path / "a" / "summary.json").read_text())["mesh"]["elements"]
    bad_msh = tmp_path / "bad.msh"
    import gmsh

    gmsh.initialize()
    gmsh.model.add("x")
    gmsh.model.occ.addRectangle(0, 0, 0, 1e-3, 1e-3)
    gmsh.model.occ.synchronize()
    gmsh.model.addPhysicalGroup(2, [1], 7, "stuff")
    gmsh.model.mesh.generate(2)
    gmsh.write(str(bad_msh))
    gmsh.finalize()
    bad_xdmf = tmp_path / "bad.xdmf"
    _write_square_xdmf(bad_xdmf, cell_tag=1, facet_tag=13)
    for bad, words in ((bad_msh, "cell group 'stuff'"), (bad_xdmf, "facet tag 13"),
                       (tmp_path / "missing.xdmf", "no such file")):
        refused = run_cli("run", scene, "-o", tmp_path / "c", "--set",
                          f"geometry.mesh_file='{bad}'")
        assert refused.returncode == 2
        lines = refused.stderr.strip().splitlines()
        assert len(lines) == 1 and "geometry.mesh_file" in lines[0] and words in lines[0], \
            refused.stderr
        assert not (tmp_path / "c").exists()


def test_issue23_item10_another_pads_mesh_is_refused_in_one_line(tmp_path):
    """Block1 given Block4's pad.msh or pad.xdmf (four blocks over 31 mm, the same block area)
    ran as Block4; its extent against the scene's pad refuses it, nothing written."""
    done = run_cli("mesh", SCENES / "block4.toml", "-o", tmp_path / "mesh", "--format", "msh,xdmf")
    assert done.returncode == 0, done.stderr
    for name in ("pad.msh", "pad.xdmf"):
        given = tmp_path / "mesh" / name
        r = run_cli("run", SCENES / "block1.toml", "-o", tmp_path / "out", "--set",
                    f"geometry.mesh_file='{given}'")
        assert r.returncode == 2 and r.stderr.strip().splitlines() == [
            f"treadsim run: error: geometry.mesh_file = '{given}': is another pad: it spans "
            "x 0..0.031 m, y 0..0.05 m with blocks of 0.00125 m^2, the scene's pad x 0..0.025 "
            "m, y 0..0.05 m with blocks of 0.00125 m^2 (give the mesh of this scene's "
            "geometry)"], r.stderr
        assert not (tmp_path / "out").exists()


def _write_square_xdmf(path, cell_tag: int, facet_tag: int) -> None:
    """A 1 mm unit square as XDMF: every cell ``cell_tag``, every boundary facet
    ``facet_tag``."""
    from treadsim.fem import MPI, dolfinx

    mesh = dolfinx.mesh.create_rectangle(MPI.COMM_SELF, [[0, 0], [1e-3, 1e-3]], [4, 4])
    mesh.topology.create_connectivity(1, 2)
    cells = np.arange(mesh.topology.index_map(2).size_local, dtype=np.int32)
    facets = dolfinx.mesh.exterior_facet_indices(mesh.topology)
    tags = [dolfinx.mesh.meshtags(mesh, 2, cells, np.full(len(cells), cell_tag, np.int32)),
            dolfinx.mesh.meshtags(mesh, 1, facets, np.full(len(facets), facet_tag, np.int32))]
    tags[0].name, tags[1].name = "cell_tags", "facet_tags"
    with dolfinx.io.XDMFFile(MPI.COMM_SELF, str(path), "w") as f:
        f.write_mesh(mesh)
        for t in tags:
            f.write_meshtags(t, mesh.geometry)


@pytest.mark.slow
def test_two_processes_meshing_the_same_pad_at_once_share_one_whole_entry(tmp_path):
    """Two runs started together on an empty cache (each meshes and writes the entry to a
    temporary folder renamed into place, or reads the other's): both succeed, one complete
    entry remains, no temporary folder, and a third run reads it and gives their time series."""
    import os
    import subprocess
    import sys

    from conftest import ROOT

    env = dict(os.environ, TREADSIM_MESH_CACHE=str(tmp_path / "cache"))
    runs = [subprocess.Popen([sys.executable, "-m", "treadsim", "-q", "run",
                              SCENES / "block4.toml", "-o", tmp_path / name], cwd=ROOT, env=env,
                             stderr=subprocess.PIPE, text=True) for name in ("a", "b")]
    assert all(p.wait(timeout=600) == 0 for p in runs), [p.stderr.read() for p in runs]
    assert len(_entries(tmp_path / "cache")) == 1
    third = subprocess.run([sys.executable, "-m", "treadsim", "-q", "run", SCENES / "block4.toml",
                            "-o", tmp_path / "c"], cwd=ROOT, env=env, timeout=600)
    assert third.returncode == 0
    import json

    assert json.loads((tmp_path / "c" / "summary.json").read_text())["mesh"]["source"] == "cache"
    assert _series(tmp_path / "a") == _series(tmp_path / "b") == _series(tmp_path / "c")


def test_summary_reports_the_linear_solver_and_the_override_gives_the_same_run(tmp_path,
                                                                              monkeypatch):
    """Block4 (4,192 dofs): ``auto`` takes MUMPS, ``numerics.linear_solver = "iterative"`` CG +
    GAMG (summary.json says which, with its iterations), and the milestones agree to the
    table tolerance."""
    import treadsim
    from treadsim.scene import load_scene

    monkeypatch.setenv("TREADSIM_MESH_CACHE", str(tmp_path))
    auto = treadsim.run(load_scene(SCENES / "block4.toml")).summary
    iterative = treadsim.run(load_scene(SCENES / "block4.toml",
                                        ["numerics.linear_solver=iterative"])).summary
    assert auto["reduced"]["linear_solver"] == "direct" and auto["ksp_iterations"] == 1
    assert iterative["reduced"]["linear_solver"] == "iterative"
    assert iterative["ksp_iterations"] == iterative["reduced"]["ksp_iterations"] > 1
    tolerance = auto["scene"]["numerics"]["table_tolerance"]
    for key, t in auto["milestones"]["separation"].items():
        assert iterative["milestones"]["separation"][key] == pytest.approx(t, rel=tolerance)


def _damage(entry, how: str) -> None:
    """Damage a cache entry the way a full disk, a killed copy or a hand edit does."""
    import json

    if how == "truncated h5":
        with open(entry / "pad.h5", "r+b") as fh:
            fh.truncate(1000)
    elif how == "empty h5":
        (entry / "pad.h5").write_bytes(b"")
    elif how == "garbled xdmf":
        (entry / "pad.xdmf").write_text((entry / "pad.xdmf").read_text().replace("Topology",
                                                                                 "Topolxgy"))
    else:  # wrong tags in pad.json
        facts = json.loads((entry / "pad.json").read_text())
        facts["groups"]["rim"] += 1
        (entry / "pad.json").write_text(json.dumps(facts))


@pytest.mark.parametrize("how", ["truncated h5", "empty h5", "garbled xdmf",
                                 "wrong tags in pad.json"])
def test_a_damaged_cache_entry_is_meshed_again_with_one_warning(tmp_path, monkeypatch, how):
    """A cache entry whose files are not those written is rebuilt (one warning line naming
    the file) into a whole entry that the next run reads; the runs give the first's series."""
    import json

    cache = tmp_path / "cache"
    monkeypatch.setenv("TREADSIM_MESH_CACHE", str(cache))
    first = run_cli("-q", "run", SCENES / "block4.toml", "-o", tmp_path / "a")
    assert first.returncode == 0, first.stderr
    entry, = _entries(cache)
    _damage(entry, how)
    again = run_cli("-q", "run", SCENES / "block4.toml", "-o", tmp_path / "b")
    assert again.returncode == 0, again.stderr
    lines = again.stderr.strip().splitlines()
    assert len(lines) == 1, again.stderr
    assert lines[0].startswith(f"treadsim run: warning: mesh cache: {entry}/")
    assert lines[0].endswith(": meshing the pad again")
    third = run_cli("-q", "run", SCENES / "block4.toml", "-o", tmp_path / "c")
    assert third.returncode == 0 and third.stderr == ""
    sources = [json.loads((tmp_path / n / "summary.json").read_text())["mesh"]["source"]
               for n in "bc"]
    assert sources == ["meshed", "cache"]
    assert _entries(cache) == [entry]
    assert _series(tmp_path / "a") == _series(tmp_path / "b") == _series(tmp_path / "c")


RANK_CACHE = """
import os, sys
rank = int(os.environ.get("PMI_RANK", os.environ.get("OMPI_COMM_WORLD_RANK", "0")))
os.environ["TREADSIM_MESH_CACHE"] = sys.argv[1 + rank]
from treadsim.cli import main
raise SystemExit(main(sys.argv[3:]))
"""
"""``treadsim ARGS`` with rank r's mesh cache in argv[1 + r] (as node-local caches are)."""


@pytest.mark.mpi
def test_a_cache_entry_damaged_on_one_rank_is_meshed_again_on_both(tmp_path):
    """Under ``mpiexec -n 2``: an entry damaged as both ranks see it is rebuilt; one damaged
    only in rank 1's cache (rank 0's is whole) is one warning line and a run from the gmsh
    model: no hang, the series of the run that meshed (to rounding: another partition)."""
    import json
    import shutil

    from conftest import run_python

    script = tmp_path / "rank_cache.py"
    script.write_text(RANK_CACHE)
    shared, other = tmp_path / "shared", tmp_path / "other"

    def run(name, caches):
        r = run_python(script, *caches, "-q", "run", SCENES / "block4.toml", "-o",
                       tmp_path / name, ranks=2, timeout=300)
        assert r.returncode == 0, r.stderr
        return r.stderr.strip().splitlines(), json.loads(
            (tmp_path / name / "summary.json").read_text())["mesh"]["source"]

    assert run("a", (shared, shared)) == ([], "meshed")
    entry, = _entries(shared)
    shutil.copytree(shared, other)
    _damage(entry, "truncated h5")
    lines, source = run("b", (shared, shared))
    assert source == "meshed" and lines == [
        f"treadsim run: warning: mesh cache: {entry}/pad.h5 is not the file written: "
        "meshing the pad again"]
    _damage(other / entry.name, "empty h5")
    lines, source = run("c", (shared, other))
    assert source == "meshed" and lines == [
        f"treadsim run: warning: mesh cache: {other / entry.name}/pad.h5 is not the file "
        "written: meshing the pad again"]
    assert _series(tmp_path / "a") == _series(tmp_path / "b")
    rows = [list(csv.DictReader(open(tmp_path / n / "timeseries.csv"))) for n in "ac"]
    assert len(rows[0]) == len(rows[1])  # c: the gmsh model distributed, another partition
    for a, c in zip(*rows):
        assert float(a["separation_m"]) == pytest.approx(float(c["separation_m"]), rel=1e-12)
