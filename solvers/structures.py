"""The block structures and the two methods of solving a film: the one place that builds a
model from a resolved scene.

``STRUCTURES`` holds one builder per ``effects.block`` choice (the rigid plate, the Winkler
layer, the 3D elastic body), each a time-stepped ``blocks.BlockModel`` for the full method.
The reduced method (``numerics.method = "reduced"``) is not a structure but a way of solving
a rigid block: the resistance table of the pad and an ODE in its separation
(``reduced.ReducedFilm``). ``film_setting`` takes what every model is built from out of the
scene and its effects, once; ``film_model`` picks the method, then the structure.
Where to add a structure: one builder here, its effect choice (docs/design.md s. 8).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FilmSetting:
    """What a film model is built from (SI).

    Attributes:
        scene: the resolved scene.  closures: its ``Closures`` (with the interface's law).
        pad: the meshed pad.  fluxes: the film's flux terms (``physics.film.flux_terms``).
        law: the fluid's ``FlowLaw``.
        sliding: ``(velocity m/s, start s, contact_coefficient)``, None: standing.
        free_tilt: ``(pivot x m, plate length m, lever arm m)``, None: held level.
        held_separation: gap control's u (m), None: force control.
        cavitation_pressure: p_cav of mass-conserving cavitation (Pa), None: a full film.
        options: ``(scene's numerics.petsc_options, command-line PETSc words)``.
        modulus_scale: factor on a compliant layer's effective moduli (tests).
    """

    scene: object
    closures: object
    pad: object
    fluxes: list
    law: object
    sliding: tuple | None
    free_tilt: tuple | None
    held_separation: float | None
    cavitation_pressure: float | None
    options: tuple
    modulus_scale: float = 1.0


def film_setting(scene, closures, effects: dict, pad, petsc_args, modulus_scale: float = 1.0
                 ) -> FilmSetting:
    """The ``FilmSetting`` of a resolved scene and its effects record."""
    from treadsim.physics.film import flux_terms
    from treadsim.physics.rheology import flow_law

    s = scene
    sliding = None if effects["sliding"]["choice"] == "none" else (
        s.sliding.velocity, s.sliding.start, s.friction.contact_coefficient)
    tilt = effects["tilt"]
    free_tilt = None if tilt["choice"] != "free" else (
        tilt["numbers"]["pivot_x_m"], tilt["numbers"]["plate_length_m"],
        tilt["numbers"]["lever_arm_m"])
    cavitation = (s.fluid.cavitation_pressure
                  if effects["cavitation"]["choice"] == "mass-conserving" else None)
    return FilmSetting(s, closures, pad, flux_terms(s, effects), flow_law(s.fluid), sliding,
                       free_tilt, s.load.initial_separation if s.load.mode == "gap" else None,
                       cavitation, (s.numerics.petsc_options, list(petsc_args)), modulus_scale)


def _rigid(f: FilmSetting):
    from .rigid import RigidFilm

    s = f.scene
    return RigidFilm(f.pad, f.closures, s.fluid.viscosity, s.load.nominal_pressure,
                     s.numerics.element_degree, *f.options, fluxes=f.fluxes,
                     geometry=s.geometry, held_separation=f.held_separation,
                     sliding=f.sliding, cavitation_pressure=f.cavitation_pressure,
                     free_tilt=f.free_tilt, law=f.law, linear_solver=s.numerics.linear_solver)


def _compliant(f: FilmSetting):
    from .compliant import CompliantFilm

    s = f.scene
    return CompliantFilm(f.pad, f.closures, s.fluid.viscosity, s.load.nominal_pressure,
                         s.rubber.youngs_modulus, s.rubber.thickness, *f.options,
                         modulus_scale=f.modulus_scale, fluxes=f.fluxes, geometry=s.geometry,
                         sliding=f.sliding, law=f.law, free_tilt=f.free_tilt,
                         held_separation=f.held_separation,
                         cavitation_pressure=f.cavitation_pressure,
                         linear_solver=s.numerics.linear_solver)


def _elastic(f: FilmSetting):
    from treadsim.geometry.extrude import pad_body

    from .elastic_film import ELASTIC_LAYERS, ElasticFilm

    s = f.scene
    body = pad_body(s.geometry, s.numerics, s.rubber.thickness, ELASTIC_LAYERS,
                    f.pad.mesh.comm)
    return ElasticFilm(f.pad, body, f.closures, s.fluid.viscosity, s.load.nominal_pressure,
                       s.rubber.youngs_modulus, s.rubber.poisson_ratio, s.rubber.thickness,
                       *f.options, fluxes=f.fluxes, geometry=s.geometry, law=f.law,
                       coupling_tolerance=s.numerics.coupling_tolerance, sliding=f.sliding,
                       free_tilt=f.free_tilt, held_separation=f.held_separation,
                       cavitation_pressure=f.cavitation_pressure)


STRUCTURES = {"rigid": _rigid, "compliant": _compliant, "elastic": _elastic}
"""``effects.block`` -> the builder of its time-stepped block model."""


def _reduced(f: FilmSetting):
    from .homogenize import homogenized_level
    from .reduced import ReducedFilm

    s = f.scene
    return ReducedFilm(f.pad, f.closures, s.fluid.viscosity, s.load.nominal_pressure,
                       s.numerics.element_degree, *f.options, homogenized_level(s.geometry),
                       sliding=f.sliding, linear_solver=s.numerics.linear_solver,
                       table_tolerance=s.numerics.table_tolerance)


def film_model(setting: FilmSetting, method: str, structure: str):
    """The model that solves the film: the reduced method's ``ReducedFilm`` (a rigid block;
    ``treadsim.problem`` refuses it for another), or ``structure``'s block model for the full
    method."""
    if method == "reduced":
        return _reduced(setting)
    return STRUCTURES[structure](setting)
