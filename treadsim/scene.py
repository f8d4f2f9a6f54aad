"""Scene files: the typed, validated description of one squeeze-out problem (docs/design.md s. 6).

A scene is TOML with the tables ``[geometry]`` (with ``[geometry.shape]``), ``[rubber]``,
``[surface]``, ``[fluid]``, ``[load]``, ``[block]``, ``[sliding]``, ``[friction]``, ``[time]``,
``[effects]`` and ``[numerics]``. Numbers are SI; strings with a unit
(``"25 mm"``) are accepted. Every field is declared once below with its dimension, range and
default; ``load_scene`` rejects unknown keys and reports the first bad field as a one-line
``SceneError``. Nothing here meshes or solves.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .errors import SceneError
from .units import DIMENSIONS, to_si

REQUIRED = object()

MAX_LIST_ENTRIES = 1000
"""Most entries a list field (milestones, output times, profile files) may have."""

MAX_LEVELS = 6
"""Most channel levels a hierarchy may have."""

LENGTH_RANGE = dict(lo=1e-7, lo_open=False, hi=10.0)
"""Pad sizes: 0.1 um to 10 m (a tyre's contact patch is ~0.2 m, a frog's channel ~1 um)."""

ROUGHNESS_RANGE = dict(lo=1e-10, lo_open=False, hi=1e-2)
"""Roughness heights and decay lengths: 0.1 nm to 1 cm."""

WAVENUMBER_RANGE = dict(lo=1e-2, lo_open=False, hi=1e11)
"""Roughness wavenumbers: wavelengths from 600 m down to 0.06 nm (atomic)."""

MAX_VELOCITY = 100.0
"""Fastest sliding, m/s (360 km/h: a locked racing tyre)."""
MAX_TIME = 1e12
"""Longest run, s (about 30,000 years: squeeze-out tests run to 1e10 s; sliding work is bounded
by numerics.step_budget)."""

STEPS_PER_DECADE = 25
"""Time steps per decade of a rigid block's time-stepped run (Block1 to 1e4 s; the step
budget and ``treadsim plan`` count with it)."""
STEPS_PER_SLIDING_LENGTH = 20
"""After the sliding start, at least this many steps per block length slid (L/U): the
full method's largest step, and the reduced method's samples."""


def _f(kind, default=REQUIRED, *, lo=None, lo_open=True, hi=None, hi_open=False, choices=None,
       doc=""):
    """Declare a scene field: ``kind`` is a dimension of ``units.DIMENSIONS`` or one of
    int, bool, choice, choices, path, paths, options, section:<Class>, sections:<Class>,
    list:<dimension>."""
    meta = dict(kind=kind, lo=lo, lo_open=lo_open, hi=hi, hi_open=hi_open, choices=choices,
                doc=doc)
    if default is REQUIRED:
        return field(default=None, metadata=meta | {"required": True})
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda d=default: type(d)(d), metadata=meta)
    if dataclasses.is_dataclass(default) and isinstance(default, type):
        return field(default_factory=default, metadata=meta)
    return field(default=default, metadata=meta)


TREATMENTS = ("absent", "drained", "resolved", "homogenized", "auto")
SIDES = ("x-", "x+", "y-", "y+")
GEOMETRY_FIELDS = {
    "rectangle": ({"length", "width"}, {"drained_sides"}),
    "disc": ({"radius"}, set()),
    "blocks": ({"length", "width", "count"},
               {"gap", "channel_depth", "treatment", "drained_sides"}),
    "grooves": ({"length", "width", "levels"}, {"drained_sides"}),
    "grid": ({"length", "width", "levels"}, {"drained_sides"}),
    "hexpad": ({"radius", "levels"}, {"region", "sector_angle", "patch_size"}),
}
"""kind -> (required fields, optional fields) besides ``kind``: the schema of each kind
(its code is its entry in ``geometry.kinds``)."""
GEOMETRY_KINDS = tuple(GEOMETRY_FIELDS)


@dataclass
class Level:
    """One level of a channel hierarchy (coarsest first)."""

    pitch: float = _f("length", **LENGTH_RANGE, doc="distance between channel centre lines, m")
    channel_width: float = _f("length", **LENGTH_RANGE, doc="channel width, m")
    channel_depth: float = _f("length", 1e-3, **LENGTH_RANGE, doc="channel depth, m")
    treatment: str = _f("choice", "resolved", choices=TREATMENTS,
                        doc="how the level enters the model (docs/design.md s. 2)")
    pitch_y: float | None = _f("length", None, **LENGTH_RANGE,
                               doc="grid only: pitch along y, m (default: pitch)")


SHAPE_KINDS = ("flat", "tilt", "tilt-flat", "step", "crown")
SHAPED_GEOMETRIES = {
    "rectangle": lambda g: [(0.0, g.length)],
    "blocks": lambda g: [(i * (g.length + (g.gap or 0.0)), i * (g.length + (g.gap or 0.0))
                          + g.length) for i in range(g.count)],
    "disc": lambda g: [(-g.radius, g.radius)],
}
"""Geometry kinds whose blocks can carry a shaped lower surface and slide, with the x
intervals ``(x0, x1)`` (m) of their blocks in the mesh's coordinates (rectangle and blocks
start at x = 0, a disc is centred at the origin): part of the schema, as ``GEOMETRY_FIELDS``
(the layouts of geometry/kinds.py build the same blocks)."""


def block_extents(geometry) -> list[tuple[float, float]]:
    """The x intervals ``(x0, x1)`` of the pad's blocks (m), for a kind of
    ``SHAPED_GEOMETRIES`` (ValueError for another)."""
    extents = SHAPED_GEOMETRIES.get(geometry.kind)
    if extents is None:
        raise ValueError(f"geometry.kind = {geometry.kind!r} has no shaped blocks")
    return extents(geometry)


@dataclass
class Shape:
    """The block's lower surface above its lowest point, h_s(x) >= 0 with min 0, applied to
    each block (treadsim/physics/shape.py); the film is h = u + h_s + d."""

    kind: str = _f("choice", "flat", choices=SHAPE_KINDS,
                   doc="flat | tilt (rise) | tilt-flat (rise, flat_length) | step "
                       "(step_height, step_length) | crown (crown_radius)")
    rise: float | None = _f("length", None, lo=-10.0, lo_open=False, hi=10.0,
                            doc="tilt, tilt-flat: gap at the x- edge minus gap at the x+ edge, m; "
                                "signed (negative: the reversed pad)")
    flat_length: float | None = _f("length", None, lo=0, hi=10.0,
                                   doc="tilt-flat: length of the flat land at the smaller-gap "
                                       "end, m (part of the block length)")
    step_height: float | None = _f("length", None, lo=0, hi=10.0,
                                   doc="step: height of the raised inlet part (Rayleigh step), m")
    step_length: float | None = _f("length", None, lo=0, hi=10.0,
                                   doc="step: length of the raised part from the x- edge, m")
    crown_radius: float | None = _f("length", None, lo=0, hi=1e4,
                                    doc="crown: h_s = (x - x_c)^2 / (2 R) about the block "
                                        "centre x_c, m")


SHAPE_FIELDS = {
    "flat": (set(), set()),
    "tilt": ({"rise"}, set()),
    "tilt-flat": ({"rise", "flat_length"}, set()),
    "step": ({"step_height", "step_length"}, set()),
    "crown": ({"crown_radius"}, set()),
}
"""shape kind -> (required fields, optional fields) besides ``kind``."""


@dataclass
class Geometry:
    """The pad: its kind and sizes (m). Which fields a kind uses is in ``GEOMETRY_FIELDS``."""

    kind: str = _f("choice", choices=GEOMETRY_KINDS, doc="shape of the pad")
    length: float | None = _f("length", None, **LENGTH_RANGE, doc="along x (flow direction), m; "
                              "for blocks the length of each block")
    width: float | None = _f("length", None, **LENGTH_RANGE, doc="along y, m")
    radius: float | None = _f("length", None, **LENGTH_RANGE, doc="disc and hexpad radius, m")
    drained_sides: list = _f("choices", list(SIDES), choices=SIDES,
                             doc="sides held at p = 0; the others are closed (no flux)")
    count: int | None = _f("int", None, lo=1, lo_open=False, hi=1000,
                           doc="blocks: number of blocks")
    gap: float | None = _f("length", None, **LENGTH_RANGE,
                           doc="blocks: channel width between blocks, m")
    channel_depth: float = _f("length", 1e-3, **LENGTH_RANGE, doc="blocks: channel depth, m")
    treatment: str = _f("choice", "drained", choices=("drained", "resolved"),
                        doc="blocks: treatment of the channels between blocks")
    levels: list = _f("sections:Level", [], doc="channel levels, coarsest first")
    region: str = _f("choice", "full", choices=("full", "sector", "patch"),
                     doc="hexpad: whole pad, a symmetric sector, or a square patch")
    sector_angle: float = _f("angle", math.pi / 3, lo=0, hi=2 * math.pi,
                             doc="hexpad sector opening angle, rad")
    patch_size: float | None = _f("length", None, **LENGTH_RANGE, doc="hexpad patch side, m")
    shape: Shape = _f("section:Shape", Shape, doc="the lower surface of each block")
    mesh_file: str | None = _f("path", None, doc="a gmsh .msh with the physical groups of "
                               "docs/geometry.md, or an XDMF with their tags (treadsim mesh), of "
                               "this pad, used instead of meshing it (every kind; the levels "
                               "still give the channel depths; its extent and block area must "
                               "be the scene's)")


@dataclass
class Rubber:
    youngs_modulus: float = _f("pressure", 5e6, lo=0, hi=1e12, doc="Young's modulus E, Pa")
    poisson_ratio: float = _f("dimensionless", 0.5, lo=-1, hi=0.5, doc="Poisson ratio nu")
    thickness: float = _f("length", 6e-3, **LENGTH_RANGE, doc="layer thickness h0, m")

    @property
    def effective_modulus(self) -> float:
        """Plane-strain modulus E* = E / (1 - nu^2), Pa."""
        return self.youngs_modulus / (1.0 - self.poisson_ratio**2)


SURFACE_MODELS = ("smooth", "exponential", "self-affine", "spectrum", "profiles")


@dataclass
class Surface:
    """Roughness of one surface (``second`` adds a second surface's spectrum)."""

    model: str = _f("choice", "smooth", choices=SURFACE_MODELS, doc="roughness model")
    beta: float | None = _f("dimensionless", None, lo=0, doc="exponential: p_cont = beta E* "
                            "exp(-u/u0)")
    u0: float | None = _f("length", None, **ROUGHNESS_RANGE, doc="exponential: decay length, m")
    hurst: float | None = _f("dimensionless", None, lo=0, hi=1, hi_open=True,
                             doc="self-affine: Hurst exponent H in (0, 1)")
    rms_height: float | None = _f("length", None, **ROUGHNESS_RANGE,
                                  doc="self-affine: rms height, m")
    C0: float | None = _f("spectrum", None, lo=0, doc="self-affine: plateau C(q0), m^4 "
                          "(instead of rms_height)")
    rolloff_wavenumber: float | None = _f("wavenumber", None, **WAVENUMBER_RANGE,
                                          doc="self-affine: q0, 1/m")
    cutoff_wavenumber: float | None = _f("wavenumber", None, **WAVENUMBER_RANGE,
                                         doc="self-affine: q1, 1/m")
    rms_slope: float | None = _f("dimensionless", None, lo=0, doc="self-affine: fixes q1")
    lowest_wavenumber: float | None = _f("wavenumber", None, **WAVENUMBER_RANGE,
                                         doc="self-affine: qL, 1/m (default q0 / 10)")
    file: str | None = _f("path", None, doc="spectrum: CSV of q (1/m), C (m^4)")
    files: list = _f("paths", [], doc="profiles: CSV files of x (m), z (m)")
    second: "Surface | None" = _f("section:Surface", None, doc="a second surface; spectra add")


SURFACE_FIELDS = {
    "smooth": ({"model"}, set()),
    "exponential": ({"beta", "u0"}, set()),
    "self-affine": ({"hurst", "rolloff_wavenumber"},
                    {"rms_height", "C0", "cutoff_wavenumber", "rms_slope",
                     "lowest_wavenumber", "second"}),
    "spectrum": ({"file"}, {"second"}),
    "profiles": ({"files"}, {"second"}),
}


WATER_VAPOUR_CAVITATION_PRESSURE = -97e3
"""Gauge pressure at which water at room temperature boils under 100 kPa ambient
(vapour pressure about 3 kPa absolute), Pa. A gas-saturated fluid releases gas nearer 0."""


FLUID_MODELS = ("newtonian", "power-law", "herschel-bulkley")
"""The flow laws of ``[fluid] model`` (treadsim/physics/rheology.py, docs/rheology.md)."""
FLOW_INDEX_RANGE = dict(lo=0.1, lo_open=False, hi=2.0)
"""Flow index n: from strongly shear-thinning greases (~0.1-0.3) to shear-thickening (2)."""


@dataclass
class Fluid:
    model: str = _f("choice", "newtonian", choices=FLUID_MODELS,
                    doc="flow law: newtonian (viscosity) | power-law (consistency, "
                        "flow_index) | herschel-bulkley (consistency, flow_index, "
                        "yield_stress; flow_index = 1 is Bingham); docs/rheology.md")
    viscosity: float = _f("viscosity", 1.4, lo=0, hi=1e12, doc="newtonian: viscosity eta, Pa s")
    consistency: float | None = _f("consistency", None, lo=0,
                                   doc="power-law, herschel-bulkley: consistency K of "
                                       "tau = tau_y + K gdot^n, Pa s^n (a plain number: its "
                                       "unit depends on n); Bingham's plastic viscosity")
    flow_index: float | None = _f("dimensionless", None, **FLOW_INDEX_RANGE,
                                  doc="power-law, herschel-bulkley: flow index n (< 1 "
                                      "shear-thinning)")
    yield_stress: float | None = _f("pressure", None, lo=0,
                                    doc="herschel-bulkley: yield stress tau_y, Pa (none: use "
                                        "power-law)")
    regularization: float = _f("dimensionless", 1e-10, lo=0, hi=0.1,
                               doc="power-law, herschel-bulkley: delta, the floor of |grad p| "
                                   "over its scale p0 / sqrt(3 <psi>) and the leak of an "
                                   "unyielded film over the law's conductance at yield "
                                   "(docs/rheology.md has a study of the answers against it)")
    cavitation_pressure: float = _f("pressure", WATER_VAPOUR_CAVITATION_PRESSURE, lo=-1e9,
                                    lo_open=False, hi=0, doc="gauge pressure below which the film cavitates, "
                                              "Pa; default -97 kPa, water's vapour pressure "
                                              "under 100 kPa ambient (0: gas-saturated, the "
                                              "Swift-Stieber limit)")


FLUID_FIELDS = {
    "newtonian": (set(), {"viscosity"}),
    "power-law": ({"consistency", "flow_index"}, {"regularization"}),
    "herschel-bulkley": ({"consistency", "flow_index", "yield_stress"}, {"regularization"}),
}
"""fluid model -> (required fields, optional fields) besides ``model`` and
``cavitation_pressure`` (which every model takes)."""


INTERFACE_MODELS = ("none", "van-der-waals", "exponential")
"""The disjoining-pressure laws of ``[interface] model`` (treadsim/physics/interface.py)."""


@dataclass
class Interface:
    model: str = _f("choice", "none", choices=INTERFACE_MODELS,
                    doc="disjoining pressure of a thin film, carried beside p_cont: none | "
                        "van-der-waals (hamaker_constant) | exponential (pressure_scale, "
                        "decay_length); docs/model.md")
    hamaker_constant: float | None = _f("energy", None, lo=-1e-17, lo_open=False, hi=1e-17,
                                        doc="van-der-waals: A_H of Pi = A_H / (6 pi h^3), J "
                                            "(> 0: a wetting film that stops at "
                                            "(A_H / (6 pi p0))^(1/3); < 0: it dewets); not 0")
    pressure_scale: float | None = _f("pressure", None, lo=0,
                                      doc="exponential: P_s of Pi = P_s exp(-h / decay_length), "
                                          "Pa")
    decay_length: float | None = _f("length", None, lo=0, hi=1e-6,
                                    doc="exponential: the decay length, m (hydration forces: "
                                        "0.2-1 nm)")


INTERFACE_FIELDS = {
    "none": (set(), set()),
    "van-der-waals": ({"hamaker_constant"}, set()),
    "exponential": ({"pressure_scale", "decay_length"}, set()),
}
"""interface model -> (required fields, optional fields) besides ``model``."""


@dataclass
class Load:
    nominal_pressure: float = _f("pressure", 0.16e6, lo=0,
                                 doc="load / area of the blocks (channels excluded), Pa")
    initial_separation: float = _f("length", 100e-6, lo=1e-10, lo_open=False, hi=1.0,
                                   doc="u(t = start), m")
    mode: str = _f("choice", "force", choices=("force", "gap"),
                   doc="force: the plate is free and carries nominal_pressure; gap: the plate is "
                       "held at initial_separation and the normal force is an output")


@dataclass
class Block:
    tilt: str = _f("choice", "held", choices=("held", "free"),
                   doc="the plate's rotation about y: held level, or free under the moment "
                       "balance about the pivot (friction acting rubber.thickness below the "
                       "plate; docs/sliding.md)")
    pivot_offset: float = _f("length", 0.0, lo=-10.0, lo_open=False, hi=10.0,
                             doc="free tilt: the pivot's distance along +x from the centre of "
                                 "the blocks, m (signed, inside the blocks' x extent; 0: the "
                                 "centre)")


@dataclass
class Sliding:
    velocity: float = _f("velocity", 0.0, lo=0, lo_open=False, hi=MAX_VELOCITY,
                         doc="substrate speed along +x relative to the block, m/s (0: "
                             "stationary); fluid enters at the x- edge")
    start: float = _f("time", 0.0, lo=0, lo_open=False, hi=MAX_TIME,
                      doc="waiting time before sliding begins, s; the block only squeezes "
                          "before it, and the steps hit it exactly")
    distance: float | None = _f("length", None, lo=0,
                                doc="the slide after start, m: time.end = start + distance / "
                                    "velocity (then leave time.end out)")


@dataclass
class Friction:
    contact_coefficient: float = _f("dimensionless", 1.0, lo=0, lo_open=False,
                                    doc="shear stress of the asperity contacts over their "
                                        "pressure")


@dataclass
class Time:
    end: float = _f("time", 1e4, lo=0, hi=MAX_TIME, doc="end of the run, s")
    start: float = _f("time", 1e-6, lo=0, doc="first time after loading, s")
    milestones: list = _f("list:length", [], lo=0,
                          doc="separations whose arrival times are reported, m")
    outputs: list = _f("list:time", [], lo=0,
                       doc="times of field snapshots, s, within [time.start, time.end]")


@dataclass
class Effects:
    contact: str = _f("choice", "auto", choices=("auto", "none", "exponential", "persson"))
    flow_factor: str = _f("choice", "auto", choices=("auto", "none", "patir-cheng", "bruggeman"))
    block: str = _f("choice", "auto", choices=("auto", "rigid", "compliant", "elastic"),
                     doc="elastic: the 3D rubber body coupled to the film (docs/elastic.md)")
    cavitation: str = _f("choice", "auto", choices=("auto", "none", "mass-conserving"),
                         doc="auto: mass-conserving when the largest suction (about "
                             "eta U L / h^2) reaches -cavitation_pressure")


@dataclass
class Numerics:
    method: str = _f("choice", "auto", choices=("auto", "reduced", "full"))
    mesh_size: float = _f("dimensionless", 1.0, lo=0, doc="factor on the graded mesh sizes")
    element_degree: int = _f("int", 1, lo=1, lo_open=False, hi=2, doc="1 (P1) or 2 (P2)")
    elements_across_channel: int = _f("int", 2, lo=1, lo_open=False, hi=100,
                                      doc="minimum elements across the narrowest channel")
    element_budget: int = _f("int", 2_000_000, lo=1, lo_open=False, hi=100_000_000,
                             doc="largest element count a build may make")
    step_budget: int = _f("int", 100_000, lo=1, lo_open=False, hi=1_000_000_000,
                          doc="most time steps a run may take, as estimated before it starts "
                              "(``estimated_steps``: treadsim plan shows the count)")
    time_tolerance: float = _f("dimensionless", 1e-4, lo=1e-10, lo_open=False, hi=1,
                               hi_open=True,
                               doc="relative local error per time step")
    coupling_tolerance: float = _f("dimensionless", 1e-6, lo=1e-12, lo_open=False, hi=1,
                                   hi_open=True,
                                   doc="elastic block: the film-body iteration stops when the "
                                       "rms change of its correction is below this fraction "
                                       "of the mean separation (docs/elastic.md)")
    table_tolerance: float = _f("dimensionless", 1e-3, lo=1e-8, lo_open=False, hi=1,
                                hi_open=True,
                                doc="reduced method: relative interpolation error of its "
                                    "resistance table, checked at interval midpoints")
    table_points: int = _f("int", 60, lo=5, lo_open=False, hi=1000,
                           doc="reduced method: most separations its resistance table solves")
    linear_solver: str = _f("choice", "auto", choices=("auto", "direct", "iterative"),
                            doc="MUMPS LU (direct) or an iterative solver: CG with GAMG for "
                                "the reduced method's resistance solves, FGMRES with the real "
                                "dofs' Schur complement and GAMG for the transient systems "
                                "(not with mass-conserving cavitation); auto: iterative from "
                                "solvers/options.py ITERATIVE_DOFS, TRANSIENT_ITERATIVE_DOFS "
                                "unknowns on")
    closure_points: int = _f("int", 200, lo=8, lo_open=False, hi=10_000,
                             doc="points of the roughness closure tables (cached on disk)")
    petsc_options: dict = _f("options", {}, doc="PETSc options, e.g. {ksp_type = 'preonly'}")


@dataclass
class Scene:
    geometry: Geometry = _f("section:Geometry")
    rubber: Rubber = _f("section:Rubber", Rubber)
    surface: Surface = _f("section:Surface", Surface)
    fluid: Fluid = _f("section:Fluid", Fluid)
    interface: Interface = _f("section:Interface", Interface)
    load: Load = _f("section:Load", Load)
    block: Block = _f("section:Block", Block)
    sliding: Sliding = _f("section:Sliding", Sliding)
    friction: Friction = _f("section:Friction", Friction)
    time: Time = _f("section:Time", Time)
    effects: Effects = _f("section:Effects", Effects)
    numerics: Numerics = _f("section:Numerics", Numerics)
    source: str | None = field(default=None, metadata={"kind": "internal", "doc": ""})

    def to_dict(self) -> dict:
        """The resolved scene, all numbers SI (for summary.json)."""
        d = dataclasses.asdict(self)
        d.pop("source")
        return d


_SECTIONS = {c.__name__: c for c in (Level, Shape, Geometry, Rubber, Surface, Fluid, Interface,
                                      Load, Block, Sliding, Friction, Time, Effects, Numerics)}


def _range_text(m) -> str:
    parts = []
    unit = DIMENSIONS.get(m["kind"].removeprefix("list:"), "")
    unit = f" {unit}" if unit else ""
    if m["lo"] is not None:
        parts.append(f"{'>' if m['lo_open'] else '>='} {m['lo']:g}{unit}")
    if m["hi"] is not None:
        parts.append(f"{'<' if m['hi_open'] else '<='} {m['hi']:g}{unit}")
    return " and ".join(parts)


def _check_range(path, raw, x, m):
    if math.isnan(x) or math.isinf(x):
        raise SceneError(path, raw, "must be a finite number")
    lo, hi = m["lo"], m["hi"]
    bad = (lo is not None and (x <= lo if m["lo_open"] else x < lo)) or \
          (hi is not None and (x >= hi if m["hi_open"] else x > hi))
    if bad:
        raise SceneError(path, raw, f"must be {_range_text(m)}")


def _convert(path: str, raw, m, base: Path | None):
    kind = m["kind"]
    if kind.startswith("section:"):
        if not isinstance(raw, dict):
            raise SceneError(path, raw, "must be a table")
        return _load(_SECTIONS.get(kind[8:]) or Surface, raw, path, base)
    if kind.startswith("sections:"):
        if not isinstance(raw, list) or not all(isinstance(r, dict) for r in raw):
            raise SceneError(path, raw, "must be an array of tables ([[...]])")
        return [_load(_SECTIONS[kind[9:]], r, f"{path}[{i + 1}]", base)
                for i, r in enumerate(raw)]
    if kind == "choice":
        if raw not in m["choices"]:
            raise SceneError(path, raw, "must be one of " + ", ".join(m["choices"]))
        return raw
    if kind == "choices":
        if not isinstance(raw, list) or any(r not in m["choices"] for r in raw):
            raise SceneError(path, raw, "must be a list of " + ", ".join(m["choices"]))
        if len(set(raw)) != len(raw):
            raise SceneError(path, raw, "must not repeat an entry")
        return list(raw)
    if kind == "int":
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise SceneError(path, raw, "must be an integer")
        _check_range(path, raw, raw, m)
        return raw
    if kind == "bool":
        if not isinstance(raw, bool):
            raise SceneError(path, raw, "must be true or false")
        return raw
    if kind in ("path", "paths"):
        items = [raw] if kind == "path" else raw
        if not isinstance(items, list) or not items or not all(isinstance(s, str) for s in items):
            raise SceneError(path, raw, "must be a file name" if kind == "path"
                             else "must be a non-empty list of file names")
        if len(items) > MAX_LIST_ENTRIES:
            raise SceneError(path, f"[{len(items)} files]", f"at most {MAX_LIST_ENTRIES} files")
        resolved = [str((base / s) if base and not Path(s).is_absolute() else Path(s))
                    for s in items]
        for s, r in zip(items, resolved):
            if not Path(r).is_file():
                raise SceneError(path, s, f"no such file ({r})")
        return resolved[0] if kind == "path" else resolved
    if kind == "options":
        if not isinstance(raw, dict) or not all(
                isinstance(v, (str, int, float, bool)) for v in raw.values()):
            raise SceneError(path, raw, "must be a table of PETSc option names to values")
        options = {str(k).lstrip("-"): v for k, v in raw.items()}
        for name, value in options.items():
            _check_petsc_option(f"{path}.{name}", name, value)
        return options
    if kind.startswith("list:"):
        if not isinstance(raw, list):
            raise SceneError(path, raw, f"must be a list of {kind[5:]}s")
        if len(raw) > MAX_LIST_ENTRIES:
            raise SceneError(path, f"[{len(raw)} entries]", f"at most {MAX_LIST_ENTRIES} entries")
        return sorted(_convert(f"{path}[{i + 1}]", r, m | {"kind": kind[5:]}, base)
                      for i, r in enumerate(raw))
    try:
        x = to_si(raw, kind)
    except ValueError as e:
        allowed = _range_text(m)
        raise SceneError(path, raw, f"{e}" + (f"; must be {allowed}" if allowed else "")) \
            from None
    _check_range(path, raw, x, m)
    return x


def _public_fields(cls) -> dict:
    """The fields of a scene class a file may set (not the internal ``source``)."""
    return {f.name: f for f in dataclasses.fields(cls) if f.metadata.get("kind") != "internal"}


def _check_known_keys(cls, data: dict, prefix: str) -> None:
    """SceneError for the first key of ``data`` that is no field of ``cls`` (with the
    nearest field name when one is close)."""
    fields = _public_fields(cls)
    for key in data:
        if key not in fields:
            what = "unknown table" if not prefix and isinstance(data[key], dict) else "unknown key"
            near = difflib.get_close_matches(str(key), list(fields), n=1)
            hint = f" (did you mean {near[0]}?)" if near else ""
            raise SceneError(f"{prefix}.{key}" if prefix else str(key), "..." if
                             isinstance(data[key], dict) else data[key],
                             f"{what}{hint}; allowed: " + ", ".join(fields))


_PETSC_TYPES = {"ksp_type": "KSP.Type", "pc_type": "PC.Type", "snes_type": "SNES.Type",
                "pc_factor_mat_solver_type": "Mat.SolverType",
                "snes_linesearch_type": "SNESLineSearch.Type"}
"""Option name endings whose value is a PETSc type, and the petsc4py class listing the types."""


def _check_petsc_option(path: str, name: str, value, zero: bool = False) -> None:
    """SceneError for a PETSc type that PETSc does not know, or a tolerance or iteration
    count that is not a positive number (PETSc would ignore or abort on them); ``zero``
    allows 0 (the command line's way to make a solve fail on purpose)."""
    ending = next((e for e in _PETSC_TYPES if name == e or name.endswith("_" + e)), None)
    if ending is not None:
        from .fem import PETSc

        holder = PETSc
        for part in _PETSC_TYPES[ending].split("."):
            holder = getattr(holder, part)
        known = sorted(v for k, v in vars(holder).items() if not k.startswith("_")
                       and isinstance(v, str))
        if value not in known:
            raise SceneError(path, value, "not a PETSc type; one of " + ", ".join(known))
    elif re.search(r"_(rtol|atol|stol|divtol)$", name):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not (value >= 0 if zero else value > 0):
            raise SceneError(path, value, f"must be a number {'>=' if zero else '>'} 0")
    elif name.endswith("_max_it"):
        if isinstance(value, bool) or not isinstance(value, int) or value < (0 if zero else 1):
            raise SceneError(path, value, f"must be an integer >= {0 if zero else 1}")


def _load(cls, data: dict, prefix: str, base: Path | None):
    fields = _public_fields(cls)
    join = (lambda n: f"{prefix}.{n}") if prefix else (lambda n: n)
    _check_known_keys(cls, data, prefix)
    values = {}
    for name, f in fields.items():
        path = join(name)
        if name in data:
            values[name] = _convert(path, data[name], f.metadata, base)
        elif f.metadata.get("required") and cls is not Geometry and cls is not Surface:
            raise SceneError(path, None, "is required")
    obj = cls(**values)
    if cls is Geometry:
        _check_geometry(obj, set(data), prefix)
    elif cls is Surface:
        _check_surface(obj, set(data), prefix)
    elif cls is Shape:
        _check_kind_fields(prefix, obj.kind, set(data), SHAPE_FIELDS)
    elif cls is Level:
        for name in ("pitch", "pitch_y"):
            pitch = getattr(obj, name)
            if pitch is not None and obj.channel_width >= pitch:
                raise SceneError(f"{prefix}.channel_width", obj.channel_width,
                                 f"must be < {name} ({pitch:g} m)")
    elif cls is Time:
        _check_time(obj, prefix)
    elif cls is Fluid:
        _check_kind_fields(prefix, obj.model, set(data) - {"cavitation_pressure"},
                           FLUID_FIELDS)
    elif cls is Interface:
        _check_kind_fields(prefix, obj.model, set(data), INTERFACE_FIELDS)
        if obj.hamaker_constant == 0:
            raise SceneError(f"{prefix}.hamaker_constant", 0.0, "must not be 0 (no film force: "
                             "use interface.model = 'none')")
    return obj


def _check_time(t: Time, prefix: str):
    if not t.start < t.end:
        raise SceneError(f"{prefix}.start", t.start, f"must be < time.end ({t.end:g} s)")
    for i, out in enumerate(t.outputs, 1):
        if not t.start <= out <= t.end:
            raise SceneError(f"{prefix}.outputs[{i}]", out, f"must be within the run: >= "
                             f"time.start ({t.start:g} s) and <= time.end ({t.end:g} s)")


def _check_kind_fields(prefix, kind, given, table):
    required, optional = table[kind]
    takes = ", ".join(sorted(required | optional)) or "no other field"
    for name in sorted(given - required - optional - {"kind", "model"}):
        raise SceneError(f"{prefix}.{name}", "...", f"is not used by {kind!r}; "
                         f"{kind!r} takes {takes}")
    for name in sorted(required - given - {"model"}):
        raise SceneError(f"{prefix}.{name}", None, f"is required for {kind!r}")


def _check_geometry(g: Geometry, given: set, prefix: str):
    if "kind" not in given:
        raise SceneError(f"{prefix}.kind", None, "is required: one of " + ", ".join(GEOMETRY_KINDS))
    _check_kind_fields(prefix, g.kind, given - {"shape", "mesh_file"}, GEOMETRY_FIELDS)
    if g.mesh_file is not None and not g.mesh_file.endswith((".msh", ".xdmf")):
        raise SceneError(f"{prefix}.mesh_file", g.mesh_file, "must be a gmsh .msh or an XDMF "
                         ".xdmf file")
    if g.count is not None and g.count > 1 and g.gap is None:  # count: blocks only
        raise SceneError(f"{prefix}.gap", None, "is required for 'blocks' with count > 1")
    if g.levels is not None and "levels" in GEOMETRY_FIELDS[g.kind][0]:
        if not g.levels:
            raise SceneError(f"{prefix}.levels", [], "needs at least one level")
        if len(g.levels) > MAX_LEVELS:
            raise SceneError(f"{prefix}.levels", f"[{len(g.levels)} levels]",
                             f"at most {MAX_LEVELS} levels")
        for i in range(1, len(g.levels)):
            fine, coarse = g.levels[i], g.levels[i - 1]
            if fine.pitch >= coarse.pitch - coarse.channel_width:
                raise SceneError(f"{prefix}.levels[{i + 1}].pitch", fine.pitch,
                                 f"levels do not nest: must be < the blocks of level {i} "
                                 f"({coarse.pitch - coarse.channel_width:g} m)")
            coarse_y = coarse.pitch_y or coarse.pitch
            if (fine.pitch_y or coarse.pitch_y) and \
                    (fine.pitch_y or fine.pitch) >= coarse_y - coarse.channel_width:
                raise SceneError(f"{prefix}.levels[{i + 1}].pitch_y", fine.pitch_y or fine.pitch,
                                 f"levels do not nest: must be < the blocks of level {i} "
                                 f"along y ({coarse_y - coarse.channel_width:g} m)")
            if fine.channel_width >= coarse.channel_width:
                raise SceneError(f"{prefix}.levels[{i + 1}].channel_width", fine.channel_width,
                                 f"levels do not nest: must be < level {i}'s "
                                 f"({coarse.channel_width:g} m)")
    if g.region == "patch" and g.patch_size is None:  # region: hexpad only
        raise SceneError(f"{prefix}.patch_size", None, "is required for region = 'patch'")
    _check_shape_fits(g, prefix)


def _check_shape_fits(g: Geometry, prefix: str):
    """A shape needs a block with an x extent, and its lengths must fit inside it."""
    shape, where = g.shape, f"{prefix}.shape"
    if shape.kind == "flat":
        return
    if g.kind not in SHAPED_GEOMETRIES:
        raise SceneError(f"{where}.kind", shape.kind, "needs geometry.kind = "
                         + " | ".join(SHAPED_GEOMETRIES) + f" (not {g.kind!r})")
    (x0, x1), *_ = block_extents(g)
    block_length = x1 - x0
    for name in ("flat_length", "step_length"):
        value = getattr(shape, name)
        if value is not None and value >= block_length:
            raise SceneError(f"{where}.{name}", value,
                             f"must be < the block length ({block_length:g} m)")


def _check_surface(s: Surface, given: set, prefix: str):
    _check_kind_fields(prefix, s.model, given, SURFACE_FIELDS)
    if s.model == "self-affine":
        if (s.rms_height is None) == (s.C0 is None):
            raise SceneError(f"{prefix}.rms_height", s.rms_height,
                             "give exactly one of rms_height and C0")
        if (s.cutoff_wavenumber is None) == (s.rms_slope is None):
            raise SceneError(f"{prefix}.cutoff_wavenumber", s.cutoff_wavenumber,
                             "give exactly one of cutoff_wavenumber and rms_slope")
        if s.cutoff_wavenumber is not None and s.cutoff_wavenumber <= s.rolloff_wavenumber:
            raise SceneError(f"{prefix}.cutoff_wavenumber", s.cutoff_wavenumber,
                             f"must be > rolloff_wavenumber ({s.rolloff_wavenumber:g} 1/m)")
        if s.lowest_wavenumber is not None and s.lowest_wavenumber > s.rolloff_wavenumber:
            raise SceneError(f"{prefix}.lowest_wavenumber", s.lowest_wavenumber,
                             f"must be <= rolloff_wavenumber ({s.rolloff_wavenumber:g} 1/m)")
    if s.second is not None and s.second.second is not None:
        raise SceneError(f"{prefix}.second.second", "...", "only two surfaces can be combined")


# --- dotted paths: --set overrides and study sweeps ------------------------------------------

_PATH_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


def set_by_path(raw: dict, key: str, value) -> None:
    """Set ``value`` at a dotted path such as ``geometry.levels[2].pitch`` (1-based index)
    in a raw scene dict, creating tables as needed."""
    parts = key.split(".")
    node = raw
    for depth, part in enumerate(parts):
        m = _PATH_PART.match(part)
        if not m:
            raise SceneError(key, value, "is not a dotted key path (e.g. geometry.levels[1].pitch)")
        name, index = m.group(1), m.group(2)
        last = depth == len(parts) - 1
        if index is None:
            if last:
                node[name] = value
                return
            node = node.setdefault(name, {})
            if not isinstance(node, dict):
                raise SceneError(key, value, f"{name} is not a table")
        else:
            seq = node.get(name)
            i = int(index) - 1
            if not isinstance(seq, list) or not 0 <= i < len(seq):
                n = len(seq) if isinstance(seq, list) else 0
                raise SceneError(key, value, f"index out of range: {name} has {n} entries")
            if last:
                seq[i] = value
                return
            node = seq[i]


def parse_override(text: str) -> tuple[str, object]:
    """``KEY=VALUE`` from the command line: VALUE is read as a TOML value, else as a string."""
    if "=" not in text:
        raise SceneError("--set", text, "must be KEY=VALUE, e.g. fluid.viscosity=1e-3")
    key, value = text.split("=", 1)
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    return key.strip(), parsed


def read_toml(path: str | Path, what: str = "scene") -> dict:
    """The raw dict of a TOML file, with a one-line error naming ``what`` (scene, study)
    when it cannot be read."""
    p = Path(path)
    if p.is_dir():
        raise SceneError(what, str(path), f"is a folder, not a {what} file (TOML)")
    if not p.is_file():
        raise SceneError(what, str(path), "no such file")
    try:
        return tomllib.loads(p.read_bytes().decode("utf-8"))
    except OSError as e:
        raise SceneError(what, str(path), f"cannot be read ({e.strerror})") from None
    except UnicodeDecodeError as e:
        raise SceneError(what, str(path), f"not UTF-8 text (byte {e.start}); save it as "
                         "UTF-8") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(str(path), "...", f"not valid TOML: {e}") from None


def scene_from_dict(raw: dict, base: Path | None = None, source: str | None = None) -> Scene:
    """Validate a raw scene dict (relative file names are taken from ``base``)."""
    _check_known_keys(Scene, raw, "")
    if "geometry" not in raw:
        raise SceneError("geometry", None, "is required: a [geometry] table")
    scene = _load(Scene, raw, "", base)
    if scene.sliding.distance is not None:
        _end_from_distance(scene, raw)
    if scene.sliding.velocity > 0 and scene.sliding.start >= scene.time.end:
        raise SceneError("sliding.start", scene.sliding.start,
                         f"must be < time.end ({scene.time.end:g} s) when sliding.velocity > 0")
    _check_step_budget(scene)
    scene.source = source
    return scene


def _end_from_distance(scene: Scene, raw: dict) -> None:
    """``time.end = sliding.start + sliding.distance / sliding.velocity`` (s), checked as a
    given ``time.end`` is."""
    sliding = scene.sliding
    if sliding.velocity == 0:
        raise SceneError("sliding.distance", sliding.distance, "needs sliding.velocity > 0")
    if isinstance(raw.get("time"), dict) and "end" in raw["time"]:
        raise SceneError("sliding.distance", sliding.distance, "sets time.end = start + "
                         "distance / velocity: give one of sliding.distance and time.end")
    scene.time.end = sliding.start + sliding.distance / sliding.velocity
    _check_time(scene.time, "time")


def estimated_steps(scene: Scene) -> tuple[float, float]:
    """``(steps of the squeeze, steps of the slide)`` a run of ``scene`` takes, estimated:
    ``STEPS_PER_DECADE`` per decade of time.end / time.start, and ``STEPS_PER_SLIDING_LENGTH``
    per block length slid after sliding.start (its sliding time scale L/U)."""
    t = scene.time
    squeeze = STEPS_PER_DECADE * math.log10(t.end / t.start)
    g, speed = scene.geometry, scene.sliding.velocity
    length = g.length if g.length is not None else 2 * (g.radius or 0.0)
    if speed == 0 or length == 0:
        return squeeze, 0.0
    slid = max(0.0, t.end - max(scene.sliding.start, t.start))
    return squeeze, STEPS_PER_SLIDING_LENGTH * slid * speed / length


def _check_step_budget(scene: Scene) -> None:
    """SceneError naming the count and its fields when ``estimated_steps`` passes
    ``numerics.step_budget``."""
    squeeze, slide = estimated_steps(scene)
    budget = scene.numerics.step_budget
    if squeeze + slide <= budget:
        return
    if slide > squeeze:
        g, sliding = scene.geometry, scene.sliding
        what = ("geometry.length" if g.length is not None else "geometry.radius")
        field, value, cure = ("sliding.velocity", sliding.velocity, "sliding.velocity or "
                              "time.end") if sliding.distance is None else \
            ("sliding.distance", sliding.distance, "sliding.distance")
        raise SceneError(field, value,
                         f"~{squeeze + slide:.3g} time steps > numerics.step_budget = "
                         f"{budget:,}: {STEPS_PER_SLIDING_LENGTH} per block length slid, "
                         f"sliding.velocity x (time.end - sliding.start) / {what} = "
                         f"{slide / STEPS_PER_SLIDING_LENGTH:.3g} lengths; lower {cure}, or "
                         "raise numerics.step_budget")
    raise SceneError("time.end", scene.time.end,
                     f"~{squeeze + slide:.3g} time steps > numerics.step_budget = {budget:,}: "
                     f"{STEPS_PER_DECADE} per decade of time.end / time.start "
                     f"({squeeze / STEPS_PER_DECADE:.3g} decades); raise time.start, lower "
                     "time.end or raise numerics.step_budget")


def ignored_fields(scene: Scene) -> list[str]:
    """Warnings, one line each, for fields the scene sets that nothing uses."""
    out = []
    if scene.block.tilt == "held" and scene.block.pivot_offset != 0:
        out.append(f"block.pivot_offset = {scene.block.pivot_offset:g} m is not used: "
                   "block.tilt = 'held' keeps the plate level (the pivot is a free tilt's)")
    return out


def load_scene(path: str | Path, overrides: list[str] | tuple = ()) -> Scene:
    """Read, override (``KEY=VALUE`` strings) and validate a scene file."""
    raw = read_toml(path)
    for text in overrides:
        set_by_path(raw, *parse_override(text))
    return scene_from_dict(raw, Path(path).parent, str(path))


# --- the scene reference (docs/scene.md is generated from the declarations above) ------------

def reference_markdown() -> str:
    """The scene-file reference: every table, field, kind, range and default."""
    lines = ["# Scene file reference", "",
             "Generated from `treadsim/scene.py` by `python -m treadsim.scene > docs/scene.md`.",
             "Numbers are SI; strings of a number and a unit (`\"25 mm\"`, `\"0.16 MPa\"`,",
             "`\"1e4 1/m\"`) are accepted; nothing in them is evaluated. `time.outputs` lie within",
             "`[time.start, time.end]`. Every study case is checked before the first one runs.", ""]
    tables = [("geometry", Geometry), ("geometry.levels", Level), ("geometry.shape", Shape),
              ("rubber", Rubber), ("surface", Surface), ("fluid", Fluid),
              ("interface", Interface), ("load", Load),
              ("block", Block), ("sliding", Sliding), ("friction", Friction), ("time", Time),
              ("effects", Effects), ("numerics", Numerics)]
    for name, cls in tables:
        lines += [f"## [{'[' + name + ']' if name == 'geometry.levels' else name}]", "",
                  "| field | kind | allowed | default | meaning |", "|---|---|---|---|---|"]
        for f in dataclasses.fields(cls):
            m = f.metadata
            if m["kind"] == "internal":
                continue
            allowed = ", ".join(m["choices"]) if m.get("choices") else _range_text(m)
            if m.get("required"):
                default = "required"
            elif f.default_factory is not dataclasses.MISSING:
                default = repr(f.default_factory())
            else:
                default = repr(f.default)
            if default.startswith("<") or default == "None" or m["kind"].startswith("section"):
                default = "-"
            lines.append(f"| `{f.name}` | {m['kind']} | {allowed} | {default} | {m['doc']} |")
        lines.append("")
    lines += ["Which geometry fields each kind takes (required; optional):", ""]
    lines += [f"- `{k}`: {', '.join(sorted(r))}; {', '.join(sorted(o)) or '-'}"
              for k, (r, o) in GEOMETRY_FIELDS.items()]
    lines += ["", "Which shape fields each kind takes (required; optional); a shape other than "
              "`flat` needs geometry.kind = " + " | ".join(SHAPED_GEOMETRIES) + ":", ""]
    lines += [f"- `{k}`: {', '.join(sorted(r)) or '-'}; {', '.join(sorted(o)) or '-'}"
              for k, (r, o) in SHAPE_FIELDS.items()]
    lines += ["", "Which surface fields each model takes (required; optional):", ""]
    lines += [f"- `{k}`: {', '.join(sorted(r))}; {', '.join(sorted(o)) or '-'}"
              for k, (r, o) in SURFACE_FIELDS.items()]
    lines += ["", "Which fluid fields each model takes (required; optional; every model also "
              "takes `cavitation_pressure`):", ""]
    lines += [f"- `{k}`: {', '.join(sorted(r)) or '-'}; {', '.join(sorted(o)) or '-'}"
              for k, (r, o) in FLUID_FIELDS.items()]
    lines += ["", "Which interface fields each model takes (required; optional):", ""]
    lines += [f"- `{k}`: {', '.join(sorted(r)) or '-'}; {', '.join(sorted(o)) or '-'}"
              for k, (r, o) in INTERFACE_FIELDS.items()]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(reference_markdown(), end="")
