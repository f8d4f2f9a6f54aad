"""Scene files: units, defaults, validation messages, overrides (no meshing, no solving)."""

import math
import re

import pytest

from conftest import SCENES
from treadsim.errors import SceneError
from treadsim.scene import load_scene, parse_override, scene_from_dict, set_by_path
from treadsim.units import to_si

RECT = {"geometry": {"kind": "rectangle", "length": "25 mm", "width": "50 mm"}}


def _raw(**sections):
    raw = {k: dict(v) for k, v in RECT.items()}
    for name, table in sections.items():
        raw.setdefault(name, {}).update(table)
    return raw


@pytest.mark.parametrize("text, dim, si", [
    ("25 mm", "length", 0.025), ("0.16 MPa", "pressure", 1.6e5), ("1.4 Pa*s", "viscosity", 1.4),
    ("1 mPa*s", "viscosity", 1e-3), ("1e4 s", "time", 1e4), ("3 ms", "time", 3e-3),
    ("1e4 1/m", "wavenumber", 1e4), ("60 deg", "angle", math.pi / 3), (0.5, "length", 0.5),
])
def test_unit_strings_become_si_numbers(text, dim, si):
    assert to_si(text, dim) == pytest.approx(si, rel=1e-12)


def test_paper_block1_scene_is_si_throughout():
    s = load_scene(SCENES / "block1.toml")
    assert (s.geometry.length, s.geometry.width) == (0.025, 0.05)
    assert s.rubber.youngs_modulus == 5e6 and s.rubber.thickness == 6e-3
    assert s.load.nominal_pressure == 1.6e5 and s.load.initial_separation == pytest.approx(1e-4)
    assert s.fluid.viscosity == 1.4
    assert s.rubber.effective_modulus == pytest.approx(5e6 / 0.75)


def test_every_ready_scene_validates():
    for path in sorted(SCENES.glob("*.toml")):
        load_scene(path)


def test_defaults_are_documented_values():
    s = scene_from_dict(_raw())
    assert s.geometry.drained_sides == ["x-", "x+", "y-", "y+"]
    assert s.time.start == 1e-6 and s.numerics.time_tolerance == 1e-4
    assert s.surface.model == "smooth" and s.effects.block == "auto"


@pytest.mark.parametrize("section, table, field, words", [
    ("fluid", {"viscosityy": 1.0}, "fluid.viscosityy", "unknown key"),
    ("fluid", {"viscosity": "fast"}, "fluid.viscosity", "not a number"),
    ("fluid", {"viscosity": "3 m"}, "fluid.viscosity", "wrong unit"),
    ("fluid", {"viscosity": -1.0}, "fluid.viscosity", "> 0"),
    ("load", {"nominal_pressure": 0}, "load.nominal_pressure", "> 0"),
    ("rubber", {"poisson_ratio": 0.7}, "rubber.poisson_ratio", "<= 0.5"),
    ("numerics", {"element_degree": 3}, "numerics.element_degree", "<= 2"),
    ("numerics", {"element_degree": 1.5}, "numerics.element_degree", "integer"),
    ("effects", {"block": "soft"}, "effects.block", "rigid, compliant"),
    ("geometry", {"drained_sides": ["x-", "z+"]}, "geometry.drained_sides", "x-, x+, y-, y+"),
    ("geometry", {"radius": "1 mm"}, "geometry.radius", "not used by 'rectangle'"),
    ("surface", {"model": "self-affine", "hurst": 1.2, "rms_height": 1e-6,
                 "rolloff_wavenumber": 1e4, "rms_slope": 0.3}, "surface.hurst", "< 1"),
    ("surface", {"model": "exponential", "beta": 0.3}, "surface.u0", "required"),
])
def test_bad_field_is_one_line_naming_field_and_rule(section, table, field, words):
    with pytest.raises(SceneError) as e:
        scene_from_dict(_raw(**{section: table}))
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(field) and words in msg


def test_levels_must_nest_and_fit_their_pitch():
    geo = {"kind": "grooves", "length": 0.04, "width": 0.04, "levels": [
        {"pitch": 0.01, "channel_width": 0.002}, {"pitch": 0.009, "channel_width": 0.001}]}
    with pytest.raises(SceneError, match=r"geometry.levels\[2\].pitch.*do not nest"):
        scene_from_dict({"geometry": geo})
    geo["levels"] = [{"pitch": 0.01, "channel_width": 0.012}]
    with pytest.raises(SceneError, match=r"geometry.levels\[1\].channel_width.*< pitch"):
        scene_from_dict({"geometry": geo})


def test_override_by_dotted_path_reaches_nested_levels():
    raw = {"geometry": {"kind": "grooves", "length": 0.04, "width": 0.04,
                        "levels": [{"pitch": 0.01, "channel_width": 0.002}]}}
    set_by_path(raw, *parse_override('geometry.levels[1].channel_width="1 mm"'))
    set_by_path(raw, *parse_override("fluid.viscosity=1e-3"))
    s = scene_from_dict(raw)
    assert s.geometry.levels[0].channel_width == pytest.approx(1e-3)
    assert s.fluid.viscosity == 1e-3
    with pytest.raises(SceneError, match="index out of range"):
        set_by_path(raw, "geometry.levels[3].pitch", 1.0)


def test_scene_reference_doc_is_current():
    from conftest import ROOT
    from treadsim.scene import reference_markdown

    assert (ROOT / "docs" / "scene.md").read_text() == reference_markdown(), \
        "regenerate: python -m treadsim.scene > docs/scene.md"


@pytest.mark.mpi
def test_bad_scene_under_two_ranks_is_one_line_exit_2(tmp_path):
    from conftest import own_lines, run_cli

    bad = tmp_path / "bad.toml"
    bad.write_text('[geometry]\nkind = "rectangle"\nlength = -1\nwidth = 1\n')
    r = run_cli("run", bad, "-o", tmp_path / "out", ranks=2)
    assert r.returncode == 2
    assert own_lines(r.stderr) == [
        "treadsim run: error: geometry.length = -1: must be >= 1e-07 m and <= 10 m"]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text, dim, words", [
    ("1/0 m", "length", "not a unit: '/0 m'"),
    ("__import__('os') m", "length", "not a number with a unit"),
    ("10**10**10 m", "length", "not a unit: '**10**10 m'"),
    ("2 m**2**3", "spectrum", "not a unit"),
    ("3 (m", "length", "unbalanced parentheses"),
    ("3 furlongz", "length", "unknown unit 'furlongz'"),
    ("1.4", "viscosity", "no unit: give one (e.g. '1.4 Pa*s'), or a plain number in Pa*s"),
    ("3 m", "viscosity", "wrong unit 'm', expected a viscosity (Pa*s)"),
    ("1e999 m", "length", "must be a finite number"),
])
def test_item7_unit_strings_are_a_number_and_a_unit_nothing_evaluated(text, dim, words):
    with pytest.raises(ValueError, match=re.escape(words)):
        to_si(text, dim)


@pytest.mark.parametrize("text, dim, si", [
    ("1e4 m**-1", "wavenumber", 1e4), ("2 1/(Pa*s)", "wavenumber", None), ("5 µm", "length", 5e-6),
    (".5 mm", "length", 5e-4), ("-3 deg", "angle", -math.pi / 60), ("0.5", "dimensionless", 0.5),
    ("1e-20 m^4", "spectrum", 1e-20),
])
def test_item7_plain_units_still_convert(text, dim, si):
    if si is None:
        with pytest.raises(ValueError, match="wrong unit"):
            to_si(text, dim)
    else:
        assert to_si(text, dim) == pytest.approx(si, rel=1e-12)


def test_item9_unknown_keys_suggest_the_nearest_field():
    with pytest.raises(SceneError, match=re.escape("unknown table (did you mean geometry?)")):
        scene_from_dict({"geomtry": {"kind": "rectangle"}})
    with pytest.raises(SceneError, match=re.escape("unknown key (did you mean viscosity?)")):
        scene_from_dict(_raw(fluid={"viscosty": 1.0}))
