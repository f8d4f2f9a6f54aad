"""The one resolve step: a scene with every ``auto`` decided, its closures and its effects.

``resolve(scene)`` applies the rules of ``treadsim.effects`` once, in this order: channel
levels (``treatment = "auto"``), the closures (contact, flow factor), the block, the tilt,
sliding, cavitation, the rheology and the method.
Every command that needs a decision (run, plan, mesh, convergence, study) starts from the
``Problem`` it returns; nothing downstream decides again (docs/design.md s. 5).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .effects import (block_effect, cavitation_effect, closure_effects, interface_effect,
                      method_effect, resolve_levels, rheology_effect, sliding_effect,
                      tilt_effect)
from .errors import SceneError
from .physics.closures import Closures, closures_for_scene
from .physics.interface import interface_law
from .scene import Scene

NOT_SIMULATED_YET = (
    ("numerics.element_degree", lambda s: s.numerics.element_degree,
     lambda s: s.effects.cavitation == "mass-conserving" and s.numerics.element_degree != 1,
     "not simulated yet with mass-conserving cavitation (its film fraction is nodal, P1); "
     "set numerics.element_degree = 1 or effects.cavitation = 'none'"),
    ("effects.cavitation", lambda s: s.effects.cavitation,
     lambda s: s.effects.cavitation == "mass-conserving" and s.fluid.model != "newtonian",
     "not simulated yet with a non-Newtonian film (fluid.model); set effects.cavitation = "
     "'none'"),
    ("fluid.model", lambda s: s.fluid.model,
     lambda s: s.fluid.model != "newtonian"
     and any(lv.treatment == "homogenized" for lv in s.geometry.levels),
     "not simulated yet with a homogenized channel level (its cell problem is the Newtonian "
     "one); set the level's treatment to 'resolved' or 'drained'"),
    ("numerics.linear_solver", lambda s: s.numerics.linear_solver,
     lambda s: s.effects.cavitation == "mass-conserving" and s.numerics.linear_solver
     == "iterative",
     "not with mass-conserving cavitation (its rows min(pi, 1 - theta) leave the film block "
     "without a diagonal for GAMG); set it to 'direct' or 'auto'"),
)
"""Scene fields that validate (their names are contracts) but whose physics the solvers do not
have yet (issue 14; mass-conserving cavitation runs for the rigid block with P1): a run or
plan that asks for them, or whose ``auto`` decides them, stops with one line instead of
silently simulating something else. An entry is ``(field, its value, asked, why)``."""


def refuse_not_simulated(scene: Scene) -> None:
    """Raise a one-line SceneError for the first field of ``NOT_SIMULATED_YET`` the scene sets."""
    for name, value, asked, why in NOT_SIMULATED_YET:
        if asked(scene):
            raise SceneError(name, value(scene), why)


@dataclass(frozen=True)
class Problem:
    """A resolved scene and what it needs.

    Attributes:
        scene: the scene with every ``auto`` replaced by its decision: ``effects.contact``,
            ``effects.flow_factor``, ``effects.block``, ``effects.cavitation``,
            ``numerics.method`` and each level's ``treatment``.
        closures: the ``physics.closures.Closures`` of those decisions.
        effects: the effects record of summary.json, in this order: contact, flow_factor,
            block, tilt, sliding, cavitation, rheology, interface, method, level_1, ...; each ``{"choice", "reason", "numbers"}``.
    """

    scene: Scene
    closures: Closures
    effects: dict

    @property
    def method(self) -> str:
        """``reduced`` or ``full``."""
        return self.effects["method"]["choice"]

    @property
    def block(self) -> str:
        """``rigid`` or ``compliant``."""
        return self.effects["block"]["choice"]


def resolve(scene: Scene) -> Problem:
    """Decide every ``auto`` of a validated ``scene`` (rules: ``treadsim.effects``).

    Raises:
        SceneError: a choice the scene cannot have (a closure its surface cannot serve, the
            reduced method with a compliant block), a pad where nothing drains, a level
            layout that does not fit, or an invalid roughness file.
    """
    refuse_not_simulated(scene)
    scene, level_effects = resolve_levels(scene)
    effects = closure_effects(scene)
    scene = dataclasses.replace(scene, effects=dataclasses.replace(
        scene.effects, contact=effects["contact"]["choice"],
        flow_factor=effects["flow_factor"]["choice"]))
    closures = closures_for_scene(scene)
    interface = interface_effect(scene, closures)  # before the block: its film ends higher
    if interface["choice"] != "none":
        closures = closures.with_interface(interface_law(scene.interface))
    effects["block"] = block_effect(scene, closures)
    effects["tilt"] = tilt_effect(scene, effects["block"]["choice"])
    effects["sliding"] = sliding_effect(scene, effects["block"]["choice"],
                                        effects["tilt"]["choice"])
    effects["cavitation"] = cavitation_effect(scene, effects["sliding"]["choice"])
    effects["rheology"] = rheology_effect(scene)
    effects["interface"] = interface
    effects["method"] = method_effect(scene, effects["block"]["choice"],
                                      effects["sliding"]["choice"], effects["tilt"]["choice"],
                                      effects["rheology"]["choice"],
                                      effects["cavitation"]["choice"])
    scene = dataclasses.replace(
        scene, effects=dataclasses.replace(scene.effects, block=effects["block"]["choice"],
                                           cavitation=effects["cavitation"]["choice"]),
        numerics=dataclasses.replace(scene.numerics, method=effects["method"]["choice"]))
    refuse_not_simulated(scene)  # again: effects.cavitation = "auto" may have decided it
    return Problem(scene, closures, effects | level_effects)
