"""Bad and extreme input as a user gives it (issue 12, items 6, 7 and 9): one line on stderr
naming the field and what is allowed, exit code 2, nothing written, no hang; and no NaN or
inf ever reported as a completed result."""

import csv
import json
import math

import numpy as np
import pytest

from conftest import SCENES, run_cli
from treadsim.errors import SceneError
from treadsim.problem import resolve
from treadsim.scene import load_scene
from treadsim.units import DIMENSIONS, to_si

BLOCK1 = SCENES / "block1.toml"


def _refused(tmp_path, *args, words):
    """Run ``treadsim run`` with ``args``: one line containing ``words``, exit 2, no folder."""
    out = tmp_path / "out"
    r = run_cli("run", *args, "-o", out, timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, r.stderr
    assert len(lines) == 1 and lines[0].startswith("treadsim run: error: "), r.stderr
    assert words in lines[0], lines[0]
    assert not out.exists()
    return lines[0]


def _rejected(scene_path, override, words):
    """The one-line message ``treadsim run`` prints (its SceneError), in process: the scene
    and its closures (where the load range is checked) are built, nothing else."""
    with pytest.raises(SceneError) as e:
        resolve(load_scene(scene_path, [override]))
    assert words in str(e.value), str(e.value)
    assert "\n" not in str(e.value)


def _csv(tmp_path, text: str, name="data.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


# --- item 6: no NaN or inf as a result ---------------------------------------------------------

def test_item6_one_column_spectrum_is_refused_not_reshaped(tmp_path):
    f = _csv(tmp_path, "q\n1e4\n1e5\n1e6\n1e7\n1e8\n1e9\n")
    _refused(tmp_path, BLOCK1, "--set", f'surface={{model="spectrum", file="{f}"}}',
             words="surface.file = '%s': must be CSV of two numeric columns q (1/m), C (m^4); "
                   "line 2 is '1e4'" % f)


def test_item6_initial_separation_where_the_film_cannot_conduct_is_refused(tmp_path):
    line = _refused(tmp_path, BLOCK1, "--set", 'load.initial_separation="1 nm"',
                    words="load.initial_separation = 1e-09: below the equilibrium separation "
                          "(1.52e-06 m)")
    assert "must be >= " in line


def test_item6_film_starting_below_equilibrium_opens_with_finite_values(tmp_path):
    """0.3 um < u_eq = 1.52 um: the film takes fluid in (fluid pressure < 0), u rises."""
    out = tmp_path / "out"
    r = run_cli("run", BLOCK1, "--set", 'load.initial_separation="0.3 um"', "-o", out)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"
    with open(out / "timeseries.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    u = np.array([float(x["separation_m"]) for x in rows])
    p = np.array([float(x["fluid_pressure_pa"]) for x in rows])
    assert np.all(np.isfinite(u)) and np.all(np.isfinite(p))
    assert np.all(np.diff(u) >= 0) and u[-1] > u[0] and np.all(p < 0)


def test_item6_rows_with_nan_make_a_failed_run_never_completed(tmp_path, monkeypatch):
    """The final guard: whatever the solver returns, a NaN in the rows is a failure."""
    from treadsim.fem import MPI
    from treadsim.run import run_scene
    from treadsim.scene import load_scene
    from treadsim.solvers import reduced
    from treadsim.solvers.integrate import StepFailure

    solve = reduced.integrate

    def with_a_nan(*args, **kwargs):
        res = solve(*args, **kwargs)
        res["rate_m_per_s"][len(res["rate_m_per_s"]) // 2] = math.nan
        return res

    monkeypatch.setattr(reduced, "integrate", with_a_nan)
    out = tmp_path / "out"
    with pytest.raises(StepFailure, match="non-finite result: fluid_pressure_pa = nan"):
        run_scene(load_scene(BLOCK1), out, MPI.COMM_WORLD, [], progress=False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "non-finite" in summary["failure"]


# --- item 7: tracebacks that become one line -----------------------------------------------------

def test_item7_non_utf8_scene_and_csv_are_one_line(tmp_path):
    scene = tmp_path / "latin1.toml"
    scene.write_bytes(BLOCK1.read_bytes().replace(b"# Block1", b"# Bl\xf6ck1"))
    _refused(tmp_path, scene, words="not UTF-8 text")
    f = tmp_path / "latin1.csv"
    f.write_bytes(b"q,C\n1e4,1e-20\n1e5,1e-22 \xb5\n1e6,1e-26\n1e7,1e-30\n")
    _refused(tmp_path, BLOCK1, "--set", f'surface={{model="spectrum", file="{f}"}}',
             words=f"surface.file = '{f}': not UTF-8 text (byte 24)")


def test_item7_unit_expression_that_used_to_hang_is_one_line(tmp_path):
    _refused(tmp_path, BLOCK1, "--set", 'load.initial_separation="10**10**10 m"',
             words="load.initial_separation = '10**10**10 m': not a unit: '**10**10 m'")


@pytest.mark.parametrize("text", ["1/0 m", "__import__('os') m", "10**10**10 m", "1e4**1e4 m",
                                  "1 m**2**3"])
def test_item7_unit_expressions_are_refused_without_evaluating(text):
    _rejected(BLOCK1, f'load.initial_separation="{text}"', f"load.initial_separation = {text!r}: ")


@pytest.mark.parametrize("override, words", [
    ("time.milestones=[0]", "time.milestones[1] = 0: must be > 0 m"),
    ('time.milestones=["2 um", "-1 um"]', "time.milestones[2] = '-1 um': must be > 0 m"),
    ('load.nominal_pressure="10 MPa"', "load.nominal_pressure = 10000000.0: must be < 3.18e+06 Pa"
                                       " with rubber.youngs_modulus = 5e+06 Pa"),
    ('rubber.youngs_modulus="1 kPa"', "load.nominal_pressure = 160000.0: must be < 635 Pa with "
                                      "rubber.youngs_modulus = 1000 Pa"),
    ('numerics.petsc_options={ksp_type="bogus"}',
     "numerics.petsc_options.ksp_type = 'bogus': not a PETSc type; one of bcgs, "),
    ('numerics.petsc_options={ksp_rtol="small"}',
     "numerics.petsc_options.ksp_rtol = 'small': must be a number > 0"),
    ("numerics.closure_points=100000000",
     "numerics.closure_points = 100000000: must be >= 8 and <= 10000"),
    ('geometry.length="1e30 m"', "geometry.length = '1e30 m': must be >= 1e-07 m and <= 10 m"),
    ("numerics.element_budget=1000000000000",
     "numerics.element_budget = 1000000000000: must be >= 1 and <= 1e+08"),
])
def test_item7_bad_values_are_one_line_before_anything_runs(override, words):
    _rejected(BLOCK1, override, words)


def test_item7_bad_petsc_type_and_closure_limit_through_the_command(tmp_path):
    _refused(tmp_path, BLOCK1, "--set", 'numerics.petsc_options={ksp_type="bogus"}',
             words="numerics.petsc_options.ksp_type = 'bogus': not a PETSc type; one of bcgs, ")
    _refused(tmp_path, BLOCK1, "--set", 'load.nominal_pressure="10 MPa"',
             words="load.nominal_pressure = 10000000.0: must be < 3.18e+06 Pa")


def test_item7_grid_pitch_y_below_the_channel_width_is_one_line(tmp_path):
    _refused(tmp_path, SCENES / "grid2.toml", "--set", 'geometry.levels[1].pitch_y="3 mm"',
             words="geometry.levels[1].channel_width = 0.004: must be < pitch_y (0.003 m)")
    r = run_cli("plan", SCENES / "grid2.toml", "--set", 'geometry.levels[1].pitch_y="3 mm"')
    assert r.returncode == 2 and "triangles" not in r.stdout


def test_item7_a_million_blocks_are_refused_at_once():
    _rejected(SCENES / "block4.toml", "geometry.count=1000000",
              "geometry.count = 1000000: must be >= 1 and <= 1000")


def test_item7_spectrum_over_sixty_decades_is_refused(tmp_path):
    f = _csv(tmp_path, "q,C\n1e-30,1e10\n1,1e-10\n1e10,1e-40\n1e30,1e-90\n")
    _rejected(BLOCK1, f'surface={{model="spectrum", file="{f}"}}',
              "wavenumbers q span 1e-30..1e+30 1/m: must be within 0.01..1e+11 1/m")


def test_item7_output_that_is_a_file_or_in_proc_is_refused_before_computing(tmp_path):
    a_file = tmp_path / "taken"
    a_file.write_text("x")
    for out, words in [(a_file, "is a file, not a folder"),
                       (a_file / "sub", "is a file, not a folder"),
                       ("/proc/treadsim-out", "cannot write into /proc")]:
        r = run_cli("run", BLOCK1, "-o", out)
        assert r.returncode == 2 and r.stderr.strip().splitlines() == [
            f"treadsim run: error: -o {out}: " + r.stderr.split(f"-o {out}: ", 1)[1].strip()]
        assert words in r.stderr
    assert a_file.read_text() == "x"


# --- item 9: messages that name the real problem -------------------------------------------------

def test_item9_folder_given_as_scene_says_folder(tmp_path):
    _refused(tmp_path, tmp_path, words=f"scene = '{tmp_path}': is a folder, not a scene file")


def test_item9_misspelt_table_is_named_with_the_nearest(tmp_path):
    scene = tmp_path / "typo.toml"
    scene.write_text(BLOCK1.read_text().replace("[geometry]", "[geomtry]"))
    _refused(tmp_path, scene, words="geomtry = '...': unknown table (did you mean geometry?); "
                                    "allowed: geometry, rubber, ")


def test_item9_string_without_a_unit_asks_for_the_unit(tmp_path):
    _refused(tmp_path, BLOCK1, "--set", 'fluid.viscosity="1.4"',
             words="fluid.viscosity = '1.4': no unit: give one (e.g. '1.4 Pa*s'), or a plain "
                   "number in Pa*s")


def test_item9_tiny_length_blames_its_own_field():
    _rejected(BLOCK1, 'geometry.width="1e-30 m"', "geometry.width = '1e-30 m': must be >= 1e-07 m")


def test_item9_nan_in_a_profile_names_the_line(tmp_path):
    rows = "\n".join(f"{i * 1e-6},{'nan' if i == 7 else math.sin(i)}" for i in range(64))
    f = _csv(tmp_path, "x,z\n" + rows + "\n")
    _rejected(BLOCK1, f'surface={{model="profiles", files=["{f}"]}}',
              "surface.files = '%s': line 9 has a value that is not finite: '7e-06,nan'" % f)


def test_item9_output_time_outside_the_run_is_refused():
    _rejected(BLOCK1, 'time.outputs=["10 s", "1e5 s"]',
              "time.outputs[2] = 100000.0: must be within the run: >= time.start (1e-06 s) "
              "and <= time.end (10000 s)")


def test_item7_memory_estimate_refuses_a_mesh_that_cannot_fit(tmp_path):
    """~8e7 triangles within the largest element budget: ~100 GB by the model of
    geometry/sizing.py (measured 2.3 kB per P1 unknown), refused on a smaller machine."""
    import os

    if os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") > 9e10:
        pytest.skip("this machine has the memory for it")
    r = run_cli("plan", BLOCK1, "--set", "numerics.mesh_size=0.0025",
                "--set", "numerics.element_budget=100000000")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "numerics.mesh_size = 0.0025: ~8." in r.stderr and "GB of memory" in r.stderr


def test_item7_the_load_limit_is_full_contact_by_persson_area_law():
    """The limit named for Block1: A/A0 = erf(p / (E* h'_rms / sqrt(2))) = 0.99, with h'_rms
    the spectrum's rms slope (0.37 asked of the self-affine model)."""
    from scipy.special import erfinv

    from treadsim.physics.contact import contact_area_ratio, pressure_at_area
    from treadsim.physics.roughness import spectrum_for_surface

    scene = load_scene(BLOCK1)
    spectrum = spectrum_for_surface(scene.surface)
    e_star = scene.rubber.effective_modulus
    p = pressure_at_area(spectrum, e_star, 0.99)
    assert p == pytest.approx(erfinv(0.99) * e_star * 0.37 / math.sqrt(2), rel=1e-6)
    assert contact_area_ratio(spectrum, e_star, p) == pytest.approx(0.99, rel=1e-12)
    _rejected(BLOCK1, f"load.nominal_pressure={p * 1.001}", f"must be < {p:.3g} Pa")
    resolve(load_scene(BLOCK1, [f"load.nominal_pressure={p * 0.999}"]))


# --- issue 23: hardening and ease of use -----------------------------------------------------

def _study_file(tmp_path, sweep: str):
    path = tmp_path / "study.toml"
    path.write_text(f'[base]\nfrom = "{BLOCK1}"\nnumerics = {{ mesh_size = 4 }}\n\n' + sweep)
    return path


def test_issue23_item1_velocity_without_a_number_is_one_line_in_run_plan_and_study(tmp_path):
    words = ("sliding.velocity = 'fast': not a number with a unit (e.g. '1 mm/s'); must be "
             ">= 0 m/s and <= 100 m/s")
    _refused(tmp_path, BLOCK1, "--set", 'sliding.velocity="fast"', words=words)
    r = run_cli("plan", BLOCK1, "--set", 'sliding.velocity="fast"')
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        f"treadsim plan: error: {words}"], r.stderr
    study = _study_file(tmp_path, '[[sweep]]\nkey = "sliding.velocity"\nvalues = ["fast"]\n')
    r = run_cli("study", study, "-o", tmp_path / "out")
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        f"treadsim study: error: case 1 of 1 (sliding.velocity = 'fast'): {words}"], r.stderr


@pytest.mark.parametrize("dimension", sorted(DIMENSIONS))
def test_issue23_item1_every_dimension_has_an_example_for_its_message(dimension):
    with pytest.raises(ValueError, match=r"not a number with a unit \(e\.g\. '|give a plain"):
        to_si("fast", dimension)


@pytest.mark.parametrize("override, words", [
    ('sliding.velocity="1 c"', "sliding.velocity = '1 c': must be >= 0 m/s and <= 100 m/s"),
    ('time.end="1e300 s"', "time.end = '1e300 s': must be > 0 s and <= 1e+12 s"),
    ('rubber.youngs_modulus="1e20 Pa"',
     "rubber.youngs_modulus = '1e20 Pa': must be > 0 Pa and <= 1e+12 Pa"),
    ('fluid.viscosity="1e20 Pa*s"',
     "fluid.viscosity = '1e20 Pa*s': must be > 0 Pa*s and <= 1e+12 Pa*s"),
    ('fluid.cavitation_pressure="-1e30 Pa"',
     "fluid.cavitation_pressure = '-1e30 Pa': must be >= -1e+09 Pa and <= 0 Pa"),
    ('block.pivot_offset="1 km"', "block.pivot_offset = '1 km': must be >= -10 m and <= 10 m"),
    ('geometry.shape={kind="tilt", rise="1 km"}',
     "geometry.shape.rise = '1 km': must be >= -10 m and <= 10 m"),
])
def test_issue23_item8_unit_bearing_fields_have_sane_ranges(override, words):
    _rejected(BLOCK1, override, words)


def test_issue23_item8_100_m_s_on_a_25_mm_block_is_refused_fast_by_the_step_budget(tmp_path):
    import time

    t0 = time.perf_counter()
    line = _refused(tmp_path, BLOCK1, "--set", 'sliding.velocity="100 m/s"',
                    words="sliding.velocity = 100.0: ~8e+08 time steps > numerics.step_budget "
                          "= 100,000: 20 per block length slid, sliding.velocity x (time.end - "
                          "sliding.start) / geometry.length = 4e+07 lengths")
    assert time.perf_counter() - t0 < 30 and "time.end" in line


def test_issue23_item8_plan_counts_the_steps_and_run_refuses_past_the_budget(tmp_path):
    scene = SCENES / "block1_tilted_sliding.toml"
    r = run_cli("plan", scene)
    assert r.returncode == 0, r.stderr
    assert "time steps: ~281 (25 per decade of time, 20 per block length slid), within " \
           "numerics.step_budget 100,000" in r.stdout
    _refused(tmp_path, scene, "--set", "numerics.step_budget=200",
             words="~281 time steps > numerics.step_budget = 200")
    with pytest.raises(SceneError, match=r"^time\.end = 10000\.0: ~250 time steps > "
                       r"numerics\.step_budget = 100: 25 per decade of time\.end / time\.start "
                       r"\(10 decades\)"):
        load_scene(BLOCK1, ["numerics.step_budget=100"])


def test_issue23_item11_reduced_method_with_mass_conserving_cavitation_is_refused(tmp_path):
    _refused(tmp_path, BLOCK1, "--set", 'effects.cavitation="mass-conserving"', "--set",
             'numerics.method="reduced"', "--set", "numerics.mesh_size=4",
             words="numerics.method = 'reduced': the reduced method has no cavitation")
    named = resolve(load_scene(BLOCK1, ['effects.cavitation="mass-conserving"']))
    assert named.method == "full" and "cavitation" in named.effects["method"]["reason"]


@pytest.mark.parametrize("petsc, words", [
    (["-ksp_type", "bogus"], "-ksp_type = 'bogus': not a PETSc type; one of bcgs, "),
    (["-treadsim_rigid0_snes_rtol", "-1e-8"],
     "-treadsim_rigid0_snes_rtol = -1e-08: must be a number >= 0"),
    (["-ksp_max_it", "many"], "-ksp_max_it = 'many': must be an integer >= 0"),
])
def test_issue23_item12_a_bad_petsc_option_after_the_dashes_is_named(tmp_path, petsc, words):
    _refused(tmp_path, BLOCK1, "--set", "numerics.mesh_size=4", "--", *petsc, words=words)


@pytest.mark.parametrize("command, target", [("run", BLOCK1), ("mesh", BLOCK1),
                                             ("study", SCENES.parent / "hierarchy.toml")])
def test_issue23_item12_an_empty_output_name_is_refused_not_the_current_folder(tmp_path,
                                                                               command, target):
    r = run_cli(command, target, "-o", "", cwd=tmp_path, timeout=120)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        f"treadsim {command}: error: -o '': give a folder name (an empty one would write into "
        "the current folder; -o . says so)"], r.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args", [
    ["run", "SCENE", "--outputs", "none"],
    ["run", "--resume"],
    ["study", "STUDY", "--shard", "-1/2"],
    ["bogus"],
])
def test_a_bad_argument_is_one_line_not_the_usage_text(tmp_path, args):
    """The probe round (tools/probe.py O02, K26, Y35): argparse's errors are one line."""
    from conftest import ROOT

    words = [str(ROOT / "studies" / "scenes" / "block1.toml") if a == "SCENE" else
             str(ROOT / "studies" / "demo_sliding.toml") if a == "STUDY" else a for a in args]
    r = run_cli(*words)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "error: argument" in lines[0] and "usage" not in r.stderr


def test_an_output_name_the_file_system_refuses_is_one_line(tmp_path):
    """tools/probe.py D03: a 300-character folder name (ENAMETOOLONG)."""
    from conftest import ROOT

    r = run_cli("run", ROOT / "studies" / "scenes" / "block1.toml", "-o", tmp_path / ("x" * 300))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "not a usable folder name" in r.stderr


def test_a_newton_iterate_below_contact_prints_no_numpy_warning(tmp_path):
    """tools/probe.py G04: a 1 m rise on the 25 mm protocol block sends iterates to u <= 0,
    whose closure lookups fail the solve; the run ends in one line, without numpy's
    'invalid value' warnings."""
    from conftest import ROOT

    r = run_cli("run", ROOT / "studies" / "scenes" / "protocol_block1.toml", "-o",
                tmp_path / "out", "--set", "numerics.mesh_size=4", "--set", "time.end=12",
                "--set", 'geometry.shape.kind="tilt"', "--set", 'geometry.shape.rise="1 m"')
    assert r.returncode == 3 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "RuntimeWarning" not in r.stderr
