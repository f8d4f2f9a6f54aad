"""Geometry builders: tagged areas and drain lengths against closed forms, sizes, estimates.

Areas and lengths are integrated with dolfinx over the tagged cells and facets and compared with
arithmetic written out here from the placement rule (docs/geometry.md), not the builder's numbers.
"""

import math

import numpy as np
import pytest

import treadsim.fem  # noqa: F401 - MPI ordering before dolfinx
from treadsim.fem import dolfinx
from treadsim.geometry import build_pad, estimate_elements
from treadsim.geometry.sizing import plan_pad
from treadsim.scene import load_scene

import ufl

MM, UM = 1e-3, 1e-6


def scene(tmp_path, text, numerics=""):
    path = tmp_path / "scene.toml"
    path.write_text(text + "\n[numerics]\n" + numerics + "\n")
    return load_scene(path)


def area(pad, name):
    dx = ufl.Measure("dx", domain=pad.mesh, subdomain_data=pad.cell_tags)
    one = dolfinx.fem.Constant(pad.mesh, np.float64(1.0))
    local = dolfinx.fem.assemble_scalar(dolfinx.fem.form(one * dx(pad.groups[name])))
    return pad.mesh.comm.allreduce(local)


def length(pad, name):
    ds = ufl.Measure("ds", domain=pad.mesh, subdomain_data=pad.facet_tags)
    one = dolfinx.fem.Constant(pad.mesh, np.float64(1.0))
    local = dolfinx.fem.assemble_scalar(dolfinx.fem.form(one * ds(pad.groups[name])))
    return pad.mesh.comm.allreduce(local)


def facet_lengths(pad, name):
    """Lengths (m) of the facets of one group on this rank."""
    facets = pad.facet_tags.find(pad.groups[name])
    fv = dolfinx.mesh.entities_to_geometry(pad.mesh, 1, facets)
    x = pad.mesh.geometry.x
    return np.linalg.norm(x[fv[:, 0]] - x[fv[:, 1]], axis=1)


def build(s):
    return build_pad(s.geometry, s.numerics)


def test_rectangle_area_and_sides(tmp_path):
    s = scene(tmp_path, '[geometry]\nkind = "rectangle"\nlength = "25 mm"\nwidth = "50 mm"\n'
                        'drained_sides = ["y-", "y+"]')
    pad = build(s)
    assert area(pad, "blocks") == pytest.approx(25 * MM * 50 * MM, rel=1e-9)
    assert pad.block_area == pytest.approx(25 * MM * 50 * MM, rel=1e-9)
    assert length(pad, "rim") == pytest.approx(2 * 25 * MM, rel=1e-9)
    assert length(pad, "closed") == pytest.approx(2 * 50 * MM, rel=1e-9)
    assert pad.depth[pad.groups["blocks"]] == 0.0


def test_block4_drained_gaps_are_drain_facets(tmp_path):
    s = scene(tmp_path, '[geometry]\nkind = "blocks"\ncount = 4\nlength = "6.25 mm"\n'
                        'width = "50 mm"\ngap = "2 mm"\ntreatment = "drained"')
    pad = build(s)
    w, b = 50 * MM, 6.25 * MM
    assert area(pad, "blocks") == pytest.approx(4 * b * w, rel=1e-9)
    assert length(pad, "drain_L1") == pytest.approx(3 * 2 * w, rel=1e-9)
    assert length(pad, "rim") == pytest.approx(2 * w + 4 * 2 * b, rel=1e-9)
    assert "channels_L1" not in pad.groups


def test_blocks_resolved_channels_carry_their_depth(tmp_path):
    s = scene(tmp_path, '[geometry]\nkind = "blocks"\ncount = 3\nlength = "5 mm"\n'
                        'width = "10 mm"\ngap = "1 mm"\nchannel_depth = "3 mm"\n'
                        'treatment = "resolved"')
    pad = build(s)
    assert area(pad, "blocks") == pytest.approx(3 * 5 * MM * 10 * MM, rel=1e-9)
    assert area(pad, "channels_L1") == pytest.approx(2 * 1 * MM * 10 * MM, rel=1e-9)
    assert pad.depth[pad.groups["channels_L1"]] == pytest.approx(3 * MM)
    assert length(pad, "rim") == pytest.approx(2 * (17 + 10) * MM, rel=1e-9)


GROOVES3 = """[geometry]
kind = "grooves"
length = "40 mm"
width = "20 mm"
[[geometry.levels]]
pitch = "10 mm"
channel_width = "2 mm"
treatment = "drained"
[[geometry.levels]]
pitch = "3 mm"
channel_width = "0.5 mm"
channel_depth = "0.5 mm"
[[geometry.levels]]
pitch = "0.8 mm"
channel_width = "0.2 mm"
channel_depth = "0.1 mm"
"""


def test_grooves_three_levels_areas_and_drains(tmp_path):
    pad = build(scene(tmp_path, GROOVES3, "mesh_size = 4.0"))
    # level 1: n = round((40 + 2) / 10) = 4 blocks of (40 - 3 * 2) / 4 = 8.5 mm
    # level 2: n = round((8.5 + 0.5) / 3) = 3 blocks of (8.5 - 2 * 0.5) / 3 = 2.5 mm
    # level 3: n = round((2.5 + 0.2) / 0.8) = 3 blocks of (2.5 - 2 * 0.2) / 3 = 0.7 mm
    w = 20 * MM
    assert area(pad, "blocks") == pytest.approx(4 * 3 * 3 * 0.7 * MM * w, rel=1e-9)
    assert area(pad, "channels_L2") == pytest.approx(4 * 2 * 0.5 * MM * w, rel=1e-9)
    assert area(pad, "channels_L3") == pytest.approx(4 * 3 * 2 * 0.2 * MM * w, rel=1e-9)
    assert length(pad, "drain_L1") == pytest.approx(3 * 2 * w, rel=1e-9)
    assert length(pad, "rim") == pytest.approx(2 * w + 2 * 4 * 8.5 * MM, rel=1e-9)
    assert pad.depth[pad.groups["channels_L3"]] == pytest.approx(0.1 * MM)
    assert pad.block_area == pytest.approx(4 * 3 * 3 * 0.7 * MM * w, rel=1e-9)


def test_grid_two_levels_areas_and_drains(tmp_path):
    s = scene(tmp_path, """[geometry]
kind = "grid"
length = "60 mm"
width = "60 mm"
drained_sides = ["x-", "x+"]
[[geometry.levels]]
pitch = "20 mm"
channel_width = "4 mm"
treatment = "drained"
[[geometry.levels]]
pitch = "4 mm"
channel_width = "0.6 mm"
""", "mesh_size = 3.0")
    pad = build(s)
    b1 = (60 - 2 * 4) / 3 * MM  # n = round(64 / 20) = 3
    b2 = (b1 - 3 * 0.6 * MM) / 4  # n = round((17.33 + 0.6) / 4) = 4
    assert area(pad, "blocks") == pytest.approx(9 * 16 * b2 ** 2, rel=1e-9)
    assert area(pad, "channels_L2") == pytest.approx(9 * (b1 ** 2 - 16 * b2 ** 2), rel=1e-9)
    assert length(pad, "drain_L1") == pytest.approx(9 * 4 * b1 - 4 * 3 * b1, rel=1e-9)
    assert length(pad, "rim") == pytest.approx(2 * 3 * b1, rel=1e-9)
    assert length(pad, "closed") == pytest.approx(2 * 3 * b1, rel=1e-9)


def test_disc_area_within_the_chord_bound(tmp_path):
    r = 10 * MM
    pad = build(scene(tmp_path, '[geometry]\nkind = "disc"\nradius = "10 mm"'))
    # A chord of length c cuts off R^2 (t - sin t) / 2 with t = 2 asin(c / 2R) <= R^2 t^3 / 12;
    # summed over the rim, the missing area is at most pi R^2 t_max^2 / 6.
    t = 2 * math.asin(facet_lengths(pad, "rim").max() / (2 * r))
    missing = math.pi * r * r - area(pad, "blocks")
    assert 0 < missing <= math.pi * r * r * t * t / 6
    assert 0 < 2 * math.pi * r - length(pad, "rim") <= 2 * math.pi * r * t * t / 24


HEXPAD = """[geometry]
kind = "hexpad"
radius = "60 um"
{region}
[[geometry.levels]]
pitch = "11 um"
channel_width = "1 um"
channel_depth = "1 um"
treatment = "{treatment}"
[[geometry.levels]]
pitch = "0.5 um"
channel_width = "0.1 um"
treatment = "homogenized"
"""


def test_hexpad_sector_covers_the_sector(tmp_path):
    pad = build(scene(tmp_path, HEXPAD.format(region='region = "sector"\nsector_angle = "60 deg"',
                                              treatment="resolved")))
    r, a = 60 * UM, math.pi / 3
    total = area(pad, "blocks") + area(pad, "channels_L1")
    t = 2 * math.asin(facet_lengths(pad, "rim").max() / (2 * r))
    assert 0 < a / 2 * r * r - total <= a / 2 * r * r * t * t / 6
    assert length(pad, "symmetry") == pytest.approx(2 * r, rel=1e-9)
    assert pad.depth[pad.groups["channels_L1"]] == pytest.approx(1 * UM)


@pytest.mark.parametrize("size_um", [33.0, 10.9])  # 10.9: cut 0.05 um from Voronoi vertices
def test_hexpad_patch_cells_and_channels_tile_the_square(tmp_path, size_um):
    region = f'region = "patch"\npatch_size = "{size_um} um"'
    pad = build(scene(tmp_path, HEXPAD.format(region=region, treatment="resolved")))
    s = size_um * UM
    assert area(pad, "blocks") + area(pad, "channels_L1") == pytest.approx(s * s, rel=1e-9)
    assert length(pad, "symmetry") == pytest.approx(4 * s, rel=1e-9)
    assert "rim" not in pad.groups


def test_hexpad_drained_cells_have_hexagon_drains(tmp_path):
    pad = build(scene(tmp_path, HEXPAD.format(region="", treatment="drained"),
                      "mesh_size = 2.0"))
    # cell: regular hexagon 10 um across flats, side 10 / sqrt(3) um
    side = 10 * UM / math.sqrt(3)
    cells = round(area(pad, "blocks") / (1.5 * math.sqrt(3) * side ** 2))
    assert area(pad, "blocks") == pytest.approx(cells * 1.5 * math.sqrt(3) * side ** 2, rel=1e-9)
    assert length(pad, "drain_L1") == pytest.approx(cells * 6 * side, rel=1e-9)
    # kept: cells whose Voronoi hexagon lies within R - w, about pi (R - w)^2 / (area per cell)
    assert 0.7 < cells / (math.pi * (59 * UM) ** 2 / (math.sqrt(3) / 2 * (11 * UM) ** 2)) < 1.0


def test_sizes_graded_from_narrow_channel_to_block_middle(tmp_path):
    pad = build(scene(tmp_path, """[geometry]
kind = "grooves"
length = "20 mm"
width = "10 mm"
[[geometry.levels]]
pitch = "10 mm"
channel_width = "0.2 mm"
""", "elements_across_channel = 3"))
    mesh = pad.mesh
    tdim = mesh.topology.dim
    channel = pad.cell_tags.find(pad.groups["channels_L1"])
    blocks = pad.cell_tags.find(pad.groups["blocks"])
    h_channel = dolfinx.cpp.mesh.h(mesh._cpp_object, tdim, channel)
    h_blocks = dolfinx.cpp.mesh.h(mesh._cpp_object, tdim, blocks)
    # 3 across 0.2 mm: sizes ~0.067 mm (longest edge up to ~1.5 h); blocks 9.9 mm -> 0.99 mm
    assert h_channel.max() <= 1.6 * 0.2 * MM / 3
    assert h_blocks.max() > 10 * h_channel.max()


@pytest.mark.parametrize("text,numerics", [
    ('[geometry]\nkind = "rectangle"\nlength = "25 mm"\nwidth = "50 mm"', ""),
    ('[geometry]\nkind = "blocks"\ncount = 4\nlength = "6.25 mm"\nwidth = "50 mm"\n'
     'gap = "2 mm"', ""),
    (GROOVES3, "mesh_size = 4.0"),
    (HEXPAD.format(region='region = "sector"', treatment="resolved"), ""),
])
def test_estimate_predicts_the_element_count(tmp_path, text, numerics):
    s = scene(tmp_path, text, numerics)
    estimate = estimate_elements(s.geometry, s.numerics)
    count = build(s).info["element_count"]
    assert 0.75 < count / estimate < 1.35


def test_hexpad_lattice_build_is_linear_in_cells(tmp_path):
    """Doubling the radius (4x the cells) costs ~4x, not the ~16x of a boolean fragment."""
    import time

    from treadsim.geometry import build_model, gmsh_session

    times, cells = [], []
    for radius in ("0.125 mm", "0.25 mm"):
        s = scene(tmp_path, HEXPAD.format(region="", treatment="resolved").replace(
            '"60 um"', f'"{radius}"'))
        with gmsh_session():
            start = time.perf_counter()
            model = build_model(s.geometry, s.numerics)
            times.append(time.perf_counter() - start)
        cells.append(model.plan.layout.facts["cells"])
    assert times[1] / times[0] < 2.5 * cells[1] / cells[0]


def test_frog_pad_has_about_7000_cells_and_is_over_budget(tmp_path):
    s = scene(tmp_path, HEXPAD.format(region="", treatment="resolved").replace(
        '"60 um"', '"0.5 mm"'), "element_budget = 100000000")
    plan = plan_pad(s.geometry, s.numerics)
    assert 7000 < plan.layout.facts["cells"] < 7500
    assert plan.estimate > 2_000_000  # the default budget: a sector or homogenization is needed


@pytest.mark.parametrize("levels,blocks_mm2,channels", [
    # level 1 absent: its channels are block; level 2 cuts its 9.33 mm blocks into 3 of 2.78 mm
    ([("10 mm", "1 mm", "absent"), ("3 mm", "0.5 mm", "resolved")], 3 * 3 * (28 / 3 - 1) / 3 * 20
     + 2 * 20, {"channels_L2": 3 * 2 * 0.5 * 20}),
    # level 2 homogenized: not meshed, its blocks are continuous
    ([("10 mm", "1 mm", "resolved"), ("3 mm", "0.5 mm", "homogenized")], 3 * 28 / 3 * 20,
     {"channels_L1": 2 * 1 * 20}),
])
def test_absent_and_homogenized_levels_are_block(tmp_path, levels, blocks_mm2, channels):
    text = '[geometry]\nkind = "grooves"\nlength = "30 mm"\nwidth = "20 mm"\n' + "".join(
        f'[[geometry.levels]]\npitch = "{p}"\nchannel_width = "{w}"\ntreatment = "{t}"\n'
        for p, w, t in levels)
    pad = build(scene(tmp_path, text, "mesh_size = 2.0"))
    assert area(pad, "blocks") == pytest.approx(blocks_mm2 * MM * MM, rel=1e-9)
    for name, a in channels.items():
        assert area(pad, name) == pytest.approx(a * MM * MM, rel=1e-9)
    assert set(pad.groups) == {"blocks", "rim", *channels}
