"""Scene fields of sliding (issue 14): defaults that keep older scenes' meaning, units,
one-line errors naming the field, and the refusal of what the solvers do not simulate yet."""

import subprocess
import sys

import pytest

from conftest import SCENES
from treadsim.problem import refuse_not_simulated
from treadsim.errors import SceneError
from treadsim.scene import load_scene, scene_from_dict

RECT = {"kind": "rectangle", "length": "25 mm", "width": "50 mm"}


def _raw(geometry=None, **sections):
    raw = {"geometry": dict(RECT) | (geometry or {})}
    for name, table in sections.items():
        raw.setdefault(name, {}).update(table)
    return raw


def test_defaults_keep_the_stationary_flat_block():
    s = scene_from_dict(_raw())
    assert (s.sliding.velocity, s.sliding.start) == (0.0, 0.0)
    assert s.geometry.shape.kind == "flat"
    assert (s.block.tilt, s.load.mode) == ("held", "force")
    assert s.fluid.cavitation_pressure == -97e3
    assert s.friction.contact_coefficient == 1.0
    assert s.effects.cavitation == "auto"
    refuse_not_simulated(s)  # the defaults ask for nothing new


def test_every_ready_scene_still_validates_with_the_defaults():
    for path in sorted(SCENES.glob("*.toml")):
        s = load_scene(path)
        if "[sliding]" not in path.read_text():  # the older scenes keep their meaning
            assert s.sliding.velocity == 0.0 and s.geometry.shape.kind == "flat"


def test_sliding_fields_take_units_and_signed_rise():
    s = scene_from_dict(_raw(
        {"shape": {"kind": "tilt", "rise": "-20 um"}},
        sliding={"velocity": "1 mm/s", "start": "10 s"}, load={"mode": "gap"},
        fluid={"cavitation_pressure": "-0.5 bar"}, friction={"contact_coefficient": 0.8},
        block={"tilt": "free"}, effects={"cavitation": "mass-conserving"}))
    assert s.sliding.velocity == pytest.approx(1e-3) and s.sliding.start == 10.0
    assert s.geometry.shape.rise == pytest.approx(-20e-6)
    assert s.fluid.cavitation_pressure == pytest.approx(-5e4)
    assert s.to_dict()["geometry"]["shape"]["kind"] == "tilt"


@pytest.mark.parametrize("shape", [
    {"kind": "tilt-flat", "rise": 1e-5, "flat_length": "5 mm"},
    {"kind": "step", "step_height": "10 um", "step_length": "15 mm"},
    {"kind": "crown", "crown_radius": "2 m"},
])
def test_each_shape_kind_validates_with_its_fields(shape):
    assert scene_from_dict(_raw({"shape": shape})).geometry.shape.kind == shape["kind"]


@pytest.mark.parametrize("geometry, sections, field, words", [
    ({}, {"sliding": {"velocity": -1e-3}}, "sliding.velocity", ">= 0"),
    ({}, {"sliding": {"velocity": "1 mm"}}, "sliding.velocity", "wrong unit"),
    ({}, {"sliding": {"start": -1.0}}, "sliding.start", ">= 0"),
    ({}, {"sliding": {"velocity": 1e-3, "start": 2e4}}, "sliding.start", "< time.end"),
    ({}, {"sliding": {"speed": 1e-3}}, "sliding.speed", "unknown key"),
    ({"shape": {"kind": "wedge"}}, {}, "geometry.shape.kind", "flat, tilt, tilt-flat"),
    ({"shape": {"kind": "tilt"}}, {}, "geometry.shape.rise", "required for 'tilt'"),
    ({"shape": {"kind": "step", "rise": 1e-5, "step_height": 1e-5, "step_length": 1e-3}}, {},
     "geometry.shape.rise", "not used by 'step'"),
    ({"shape": {"kind": "flat", "crown_radius": 1.0}}, {}, "geometry.shape.crown_radius",
     "takes no other field"),
    ({"shape": {"kind": "step", "step_height": -1e-5, "step_length": 1e-3}}, {},
     "geometry.shape.step_height", "> 0"),
    ({"shape": {"kind": "crown", "crown_radius": 0}}, {}, "geometry.shape.crown_radius", "> 0"),
    ({"shape": {"kind": "tilt-flat", "rise": 1e-5, "flat_length": "25 mm"}}, {},
     "geometry.shape.flat_length", "< the block length"),
    ({"shape": {"kind": "step", "step_height": 1e-5, "step_length": "30 mm"}}, {},
     "geometry.shape.step_length", "< the block length"),
    ({"kind": "grooves", "levels": [{"pitch": 0.01, "channel_width": 1e-3}],
      "shape": {"kind": "crown", "crown_radius": 1.0}}, {}, "geometry.shape.kind",
     "needs geometry.kind"),
    ({}, {"fluid": {"cavitation_pressure": "10 kPa"}}, "fluid.cavitation_pressure", "<= 0"),
    ({}, {"fluid": {"cavitation_pressure": "1 m"}}, "fluid.cavitation_pressure", "wrong unit"),
    ({}, {"load": {"mode": "position"}}, "load.mode", "force, gap"),
    ({}, {"block": {"tilt": "loose"}}, "block.tilt", "held, free"),
    ({}, {"effects": {"cavitation": "jfo"}}, "effects.cavitation", "none, mass-conserving"),
    ({}, {"friction": {"contact_coefficient": -0.1}}, "friction.contact_coefficient", ">= 0"),
])
def test_bad_sliding_field_is_one_line_naming_field_and_rule(geometry, sections, field, words):
    with pytest.raises(SceneError) as e:
        scene_from_dict(_raw(geometry, **sections))
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(field) and words in msg


def test_shape_on_a_disc_is_measured_on_its_diameter():
    geo = {"geometry": {"kind": "disc", "radius": "5 mm",
                        "shape": {"kind": "step", "step_height": 1e-5, "step_length": "8 mm"}}}
    assert scene_from_dict(geo).geometry.shape.step_length == pytest.approx(8e-3)
    geo["geometry"]["shape"]["step_length"] = "11 mm"
    with pytest.raises(SceneError, match="< the block length"):
        scene_from_dict(geo)


@pytest.mark.parametrize("geometry, sections, field", [
    ({}, {"effects": {"cavitation": "mass-conserving"}, "numerics": {"element_degree": 2}},
     "numerics.element_degree"),
])
def test_physics_not_simulated_yet_is_refused_by_name(geometry, sections, field):
    with pytest.raises(SceneError) as e:
        refuse_not_simulated(scene_from_dict(_raw(geometry, **sections)))
    assert str(e.value).startswith(field) and "not simulated yet" in str(e.value)


def test_plan_refuses_a_pivot_outside_the_block_in_one_line_with_exit_code_2(tmp_path):
    scene = tmp_path / "slide.toml"
    scene.write_text('[geometry]\nkind = "rectangle"\nlength = "25 mm"\nwidth = "50 mm"\n'
                     '[sliding]\nvelocity = "1 mm/s"\n[block]\ntilt = "free"\n'
                     'pivot_offset = "13 mm"\n')
    r = subprocess.run([sys.executable, "-m", "treadsim", "plan", str(scene)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "block.pivot_offset" in r.stderr
    assert "-0.0125 and 0.0125 m" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


def test_plan_shows_a_free_tilt_with_its_pivot(tmp_path):
    scene = tmp_path / "slide.toml"
    scene.write_text('[geometry]\nkind = "rectangle"\nlength = "25 mm"\nwidth = "50 mm"\n'
                     '[sliding]\nvelocity = "1 mm/s"\n[block]\ntilt = "free"\n'
                     '[effects]\nblock = "rigid"\n')
    r = subprocess.run([sys.executable, "-m", "treadsim", "plan", str(scene)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "pivot at x = 0.0125 m" in r.stdout


def test_a_sliding_distance_sets_the_end_of_the_run():
    s = scene_from_dict(_raw(sliding={"velocity": "1 mm/s", "start": "60 s",
                                      "distance": "55 mm"}))
    assert s.time.end == pytest.approx(60.0 + 55.0)
    with pytest.raises(SceneError, match="sliding.distance.*give one of"):
        scene_from_dict(_raw(sliding={"velocity": "1 mm/s", "distance": "55 mm"},
                             time={"end": "100 s"}))
    with pytest.raises(SceneError, match="sliding.distance.*velocity > 0"):
        scene_from_dict(_raw(sliding={"distance": "55 mm"}))
    with pytest.raises(SceneError, match=r"time.outputs\[1\]"):  # checked against the new end
        scene_from_dict(_raw(sliding={"velocity": "1 mm/s", "distance": "5 mm"},
                             time={"outputs": ["10 s"]}))


def test_issue23_item12_p2_with_cavitation_says_what_to_set_not_that_sliding_is_coming():
    raw = _raw({}, effects={"cavitation": "mass-conserving"}, numerics={"element_degree": 2})
    with pytest.raises(SceneError) as e:
        refuse_not_simulated(scene_from_dict(raw))
    assert str(e.value) == (
        "numerics.element_degree = 2: not simulated yet with mass-conserving cavitation (its "
        "film fraction is nodal, P1); set numerics.element_degree = 1 or effects.cavitation = "
        "'none'")
