"""Study files: expansion of sweeps, and one-line errors before any case runs."""

import math
import re

import pytest

from conftest import SCENES, run_cli
from treadsim.errors import SceneError
from treadsim.scene import load_scene
from treadsim.study import load_study


def _write(tmp_path, text, name="study.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


BASE = f'base = "{SCENES / "grooves3.toml"}"\n'


def test_grid_of_two_axes_and_log_range(tmp_path):
    s = load_study(_write(tmp_path, BASE + """
[[sweep]]
key = "fluid.viscosity"
values = { log = [1e-3, 1.0, 4] }
[[sweep]]
key = "geometry.levels[2].channel_width"
values = ["0.3 mm", "0.4 mm"]
"""))
    assert len(s.cases) == 8 and s.keys == ["fluid.viscosity", "geometry.levels[2].channel_width"]
    visc = sorted({c.scene.fluid.viscosity for c in s.cases})
    assert visc == pytest.approx([1e-3, 1e-2, 1e-1, 1.0], rel=1e-12)
    widths = sorted({c.scene.geometry.levels[1].channel_width for c in s.cases})
    assert widths == pytest.approx([3e-4, 4e-4], rel=1e-12)
    assert len({c.case_id for c in s.cases}) == 8


def test_zip_pairs_values_and_hierarchy_levels_drops_the_finest(tmp_path):
    s = load_study(_write(tmp_path, BASE + """
combine = "zip"
[[sweep]]
key = "hierarchy.levels"
values = [0, 1, 2, 3]
[[sweep]]
key = "load.nominal_pressure"
values = { lin = [1e5, 4e5, 4] }
"""))
    assert [c.values["hierarchy.levels"] for c in s.cases] == [0, 1, 2, 3]
    for n, c in enumerate(s.cases):
        kept = [lv.treatment != "absent" for lv in c.scene.geometry.levels]
        assert kept == [i < n for i in range(3)]
        assert c.scene.load.nominal_pressure == pytest.approx(1e5 * (1 + n))


@pytest.mark.parametrize("sweep, words", [
    ('[[sweep]]\nkey = "fluid.viscosity"\nvalues = [1e-3, -1.0]',
     "case 2 of 2 (fluid.viscosity = -1.0): fluid.viscosity = -1.0: must be > 0 Pa*s and "
     "<= 1e+12 Pa*s"),
    ('[[sweep]]\nkey = "fluid.viscosity"\nvalues = ["abc", true]',
     "case 1 of 2 (fluid.viscosity = 'abc'): fluid.viscosity = 'abc': not a number with a unit "
     "(e.g. '1.4 Pa*s'); must be > 0 Pa*s and <= 1e+12 Pa*s"),
    ('[[sweep]]\nkey = "hierarchy.levels"\nvalues = [0, 7]',
     "case 2 of 2 (hierarchy.levels = 7): hierarchy.levels = 7: must be an integer 0..3"),
])
def test_item8_every_case_is_validated_before_the_first_runs(tmp_path, sweep, words):
    path = _write(tmp_path, BASE + sweep)
    out = tmp_path / "out"
    r = run_cli("study", path, "-o", out)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().splitlines() == [f"treadsim study: error: {words}"]
    assert not out.exists()


@pytest.mark.parametrize("sweep, words", [
    ('[[sweep]]\nkey = "fluid.viscosityy"\nvalues = [1.0]', "unknown key path"),
    ('[[sweep]]\nkey = "geometry.levels[7].pitch"\nvalues = [1.0]', "index 1..3"),
    ('[[sweep]]\nkey = "fluid.viscosity"\nvalues = []', "empty sweep"),
    ("sweep = []", "empty sweep"),
    ('[[sweep]]\nkey = "fluid.viscosity"\nvalues = { log = [0, 1, 3] }', "positive"),
    ('metrics = ["time_to_glory 3"]\n[[sweep]]\nkey = "fluid.viscosity"\nvalues = [1.0]',
     "unknown metric"),
    # issue 12 item 9: a string is not a list of metrics, and `source` is no sweep key
    ('metrics = "final_contact"\n[[sweep]]\nkey = "fluid.viscosity"\nvalues = [1.0]',
     "must be a list of strings"),
    # issue 12 item 7: counts are bounded before anything is expanded
    ('[[sweep]]\nkey = "fluid.viscosity"\nvalues = { log = [1e-3, 1.0, 100000000] }',
     "count must be >= 1 and <= 10000"),
    ('[[sweep]]\nkey = "fluid.viscosity"\nvalues = { log = [1e-3, 1.0, 1000] }\n'
     '[[sweep]]\nkey = "load.nominal_pressure"\nvalues = { log = [1e4, 1e5, 1000] }',
     "1,000,000 cases: at most 10,000"),
    # issue 23 item 12: a key that is no string, a metric named twice
    ('[[sweep]]\nkey = 5\nvalues = [1.0]',
     'sweep[1].key = 5: must be a dotted scene path in quotes, e.g. "fluid.viscosity"'),
    ('metrics = ["final_contact", "final_contact"]\n[[sweep]]\nkey = "fluid.viscosity"\n'
     'values = [1.0]', "metrics = 'final_contact': repeats a metric (column final_contact)"),
])
def test_bad_study_is_one_line_error_before_any_case(tmp_path, sweep, words):
    path = _write(tmp_path, BASE + sweep)
    with pytest.raises(SceneError, match=re.escape(words)):
        load_study(path)
    out = tmp_path / "out"
    r = run_cli("study", path, "-o", out)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert words in r.stderr and not out.exists()


def test_log_range_ends_are_exact(tmp_path):
    s = load_study(_write(tmp_path, BASE + '[[sweep]]\nkey = "rubber.youngs_modulus"\n'
                          'values = { log = [3e6, 3e8, 3] }'))
    assert [c.scene.rubber.youngs_modulus for c in s.cases] == \
        pytest.approx([3e6, 3e7, 3e8], rel=1e-12)
    assert math.isclose(s.cases[1].values["rubber.youngs_modulus"], 3e7, rel_tol=1e-12)


def test_whole_tables_swept_under_labels(tmp_path):
    s = load_study(_write(tmp_path, BASE + """
[[sweep]]
key = "surface"
labels = ["smooth pair", "rough"]
values = [{ model = "exponential", beta = 0.5, u0 = "0.1 um" },
          { model = "exponential", beta = 0.3, u0 = "20 um" }]
"""))
    assert [c.values["surface"] for c in s.cases] == ["smooth pair", "rough"]
    assert [c.scene.surface.u0 for c in s.cases] == pytest.approx([1e-7, 2e-5])


def test_base_from_a_scene_file_with_changed_tables(tmp_path):
    s = load_study(_write(tmp_path, """
[base]
from = "%s"
time = { end = "1e7 s" }
fluid = { viscosity = "1e-3 Pa*s" }

[[sweep]]
key = "load.nominal_pressure"
values = ["0.1 MPa", "0.2 MPa"]
""" % (SCENES / "block1.toml")))
    block1 = load_scene(SCENES / "block1.toml")
    for case in s.cases:
        assert case.scene.time.end == 1e7 and case.scene.fluid.viscosity == 1e-3
        assert case.scene.geometry == block1.geometry and case.scene.surface == block1.surface
        assert case.scene.time.start == block1.time.start


def test_item9_internal_source_is_not_offered_as_a_sweep_key(tmp_path):
    path = _write(tmp_path, BASE + '[[sweep]]\nkey = "sources"\nvalues = [1.0]')
    with pytest.raises(SceneError, match="unknown key path") as e:
        load_study(path)
    assert "source," not in str(e.value) and "source)" not in str(e.value)
    with pytest.raises(SceneError, match="unknown key path"):
        load_study(_write(tmp_path, BASE + '[[sweep]]\nkey = "source"\nvalues = ["x"]'))


def test_item7_study_that_is_not_utf8_is_one_line(tmp_path):
    path = tmp_path / "study.toml"
    path.write_bytes(BASE.encode() + b"title = '\xff'\n")
    r = run_cli("study", path, "-o", tmp_path / "out")
    assert r.returncode == 2 and not (tmp_path / "out").exists()
    assert r.stderr.strip().splitlines() == [
        f"treadsim study: error: study = '{path}': not UTF-8 text (byte {len(BASE) + 9}); "
        "save it as UTF-8"]


def test_plan_of_a_study_prints_each_case_s_cost_and_the_total(tmp_path):
    """``treadsim plan STUDY`` (issue 23, item 16): one line per case with its id, swept
    values, block, method and estimate, and a total that is their sum."""
    import re

    from conftest import ROOT

    out = run_cli("plan", ROOT / "studies" / "demo_sliding.toml", "--set",
                  "numerics.mesh_size=4")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    cases = [ln for ln in lines if re.match(r"\s+[0-9a-f]{12}  ", ln)]
    assert len(cases) == 2 and "count = Block1, length = 25 mm: compliant, full" in cases[0]
    each = [float(re.search(r"~([0-9.e+]+) s$", ln).group(1)) for ln in cases]
    total = float(re.search(r"estimated ([0-9.e+]+) s in all", lines[-1]).group(1))
    assert total == pytest.approx(sum(each), rel=5e-3)


def test_issue23_item8_every_ready_scene_and_study_case_is_within_the_step_budget():
    """Validation refuses a scene past numerics.step_budget, so each must load, with room."""
    from treadsim.scene import estimated_steps

    studies = sorted((SCENES.parent).glob("*.toml"))
    scenes = [load_scene(p) for p in sorted(SCENES.glob("*.toml"))]
    cases = [c.scene for p in studies for c in load_study(p).cases]
    assert len(studies) >= 19 and len(scenes) >= 9
    for scene in scenes + cases:
        assert sum(estimated_steps(scene)) <= scene.numerics.step_budget / 10, scene.source


@pytest.mark.parametrize("args", [["--shard="], ["--shard=", "--list"], ["--merge", "--shard="]])
def test_issue23_item12_an_empty_shard_is_refused_not_the_whole_study(tmp_path, args):
    path = _write(tmp_path, BASE + '[[sweep]]\nkey = "fluid.viscosity"\nvalues = [1.0, 2.0]')
    out = tmp_path / "out"
    r = run_cli("study", path, "-o", out, *args)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert ("--shard = '': must be I/N" in r.stderr or "--merge = True: assembles every "
            "finished case: give it without --case, --shard" in r.stderr), r.stderr
    assert r.stdout == "" and not out.exists()
