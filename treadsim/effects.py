"""Effects: the rules that decide each ``auto`` of a scene, with the numbers and reasons.

Every effect (docs/design.md s. 2; docs/effects.md states the rules with their
thresholds) is named by the scene or left ``auto``. The functions here decide one group each
and return, per effect, its ``choice``, the dimensionless ``numbers`` behind it and the
``reason`` in words; ``treadsim.problem.resolve`` calls them in order, once per scene. Nothing
here meshes or solves: the numbers are closed-form estimates (``physics.drainage``, the mean
psi of ``geometry.kinds``).

Rules for ``auto``:
- contact / flow_factor: none for a smooth surface; for a rough one, the richest closure the
  surface model serves (``physics.closures.richest_choices``) unless a smooth film would still
  be thicker than ``FILM_OVER_ROUGHNESS`` times the roughness scale (h_rms, or u0 of the
  exponential law) at ``time.end`` (the asperities would never touch);
- block: compliant when the layer's deflection under the fluid pressure, ``p0 h0 / E_eff``,
  exceeds ``DEFLECTION_OVER_FILM`` times the film at which the squeeze-out ends (the
  separation where contact carries the load, or the smooth film at ``time.end``); else rigid.
  The numbers add where the Winkler layer is not enough (``_winkler_limits``): the block's
  confined width ``sqrt(12 <psi>)`` over ``h0`` and, under sliding, the friction moment
  ``F_x h0 / (F_N L) = mu_c h0 / L``;
- sliding (not an ``auto`` field: decided from ``sliding.velocity``, the block and the pad):
  ``none`` when the substrate stands; ``couette`` for a compliant layer or the 3D elastic
  block (its gap follows the pressure, so the Couette flux has a divergence); ``uniform`` for a flat rigid block with no resolved channel and
  both x edges drained (the Couette flux ``(U/2) h e_x`` of a uniform film is divergence-free
  and leaves the pad where it entered it: the squeeze is that of standing still, the cheap
  method stands, sliding adds the Couette shear only) and a Newtonian film (a non-Newtonian
  film's squeeze depends on the sliding shear: docs/rheology.md); else ``couette``: the
  transient PDE with the Couette flux term;
- cavitation: none without the Couette term or where the gap never diverges along +x (a free
  tilt or the 3D elastic block may diverge: the friction's moment lowers the leading edge);
  else
  mass-conserving when the suction scale ``eta U L / h^2`` (``h`` the held gap, or in force
  control the load-carrying pressure ``p0`` once the film settles) reaches
  ``-cavitation_pressure`` (any suction with ``cavitation_pressure = 0``);
- tilt (not an ``auto`` field: ``block.tilt``): ``held`` keeps the plate level; ``free`` makes
  its rotation about y an unknown with the moment balance about the pivot (the blocks' centre
  plus ``block.pivot_offset``, on the plate, ``rubber.thickness`` above the film); a free
  tilt makes the sliding effect ``couette`` and the method ``full`` (the reduced method holds
  the plate level);
- rheology (not an ``auto`` field: ``fluid.model``): newtonian, power-law or
  herschel-bulkley, with the regularization's gradient floor and a yield stress's stall film;
  a non-Newtonian film's estimates (``film_estimate``) use the strip with the pad's
  ``<psi>``;
- method: reduced (an ODE in u over a table of the pad's resistance) for a rigid block
  with a Newtonian film, without the Couette term, a free tilt or mass-conserving cavitation,
  full (the transient PDE) otherwise;
- channel levels: see ``resolve_levels``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .errors import SceneError
from .geometry import estimate_elements
from .geometry.kinds import kind_of, pad_mean_psi, resolves_channels
from .physics.closures import SPECTRAL_MODELS, check_choice, equilibrium_separation, richest_choices
from .physics.interface import interface_law
from .physics.drainage import (equivalent_half_width, power_law_separation, smooth_separation,
                               stall_separation)
from .physics.rheology import flow_law
from .scene import SHAPED_GEOMETRIES, block_extents

FILM_OVER_ROUGHNESS = 10.0
"""A film thicker than this many roughness scales feels no asperity (p_cont ~ e^-10)."""
DEFLECTION_OVER_FILM = 0.1
"""A deflection above this fraction of the final film changes the film's shape."""
WINKLER_ASPECT = 4.0
"""At or below this confined width ``sqrt(12 <psi>)`` over the thickness the Winkler layer's
local response misses the block's edge bulge and bending on the scale ``h0`` (docs/elastic.md:
its E_eff holds for uniform compression, but a uniform pressure compresses a disc of
R/h0 = 8 twice as much as the layer says, all of it within ~h0 of the rim)."""
FRICTION_MOMENT_RATIO = 0.1
"""A friction moment ``F_x h0`` above this fraction of ``F_N L`` tilts the block."""
CLOSURE_EFFECTS = ("contact", "flow_factor")
DISJOINING_NEGLIGIBLE = 1e-3
"""A disjoining pressure below this fraction of p0 at the film's end state changes nothing."""


def _effect(choice, reason, **numbers) -> dict:
    return {"choice": choice, "reason": reason,
            "numbers": {k: (float(v) if isinstance(v, (int, float, np.floating)) else v)
                        for k, v in numbers.items()}}


def roughness_scale(surface) -> float | None:
    """The surface's height scale (m): h_rms of a spectrum, u0 of the exponential law, None
    for a smooth surface."""
    if surface.model == "exponential":
        return surface.u0
    if surface.model in SPECTRAL_MODELS:
        from .physics.roughness import spectrum_for_surface

        return spectrum_for_surface(surface).rms_height
    return None


def film_estimate(scene) -> tuple[float, float]:
    """``(<psi>, u_end)``: the pad's mean psi (m^2) and the separation (m) a smooth rigid
    block reaches at ``time.end``; SceneError when nothing drains. A non-Newtonian film is
    estimated on the strip with the same ``<psi>`` (``equivalent_half_width``): the power
    law's closed form, and with a yield stress no thinner than the strip's stall film."""
    s = scene
    mean_psi = pad_mean_psi(s.geometry)
    if math.isinf(mean_psi):
        raise SceneError("geometry.drained_sides", s.geometry.drained_sides,
                         "nothing drains: name at least one side (x-, x+, y-, y+)")
    law = flow_law(s.fluid)
    if law.linear:
        return mean_psi, smooth_separation(s.time.end, s.load.initial_separation,
                                           s.load.nominal_pressure, law.consistency, mean_psi)
    a = equivalent_half_width(mean_psi)
    u_end = power_law_separation(s.time.end, s.load.initial_separation,
                                 s.load.nominal_pressure, law, a)
    if law.yield_stress > 0:
        u_end = max(u_end, stall_separation(s.load.nominal_pressure, law.yield_stress, a))
    return mean_psi, u_end


def rheology_effect(scene) -> dict:
    """The rheology effect: the fluid's law (``fluid.model``, not an ``auto`` field), with the
    regularization's gradient floor (``delta p0 / a``, ``a`` the equivalent strip's
    half-width) that ``physics.film.rheology_flux`` uses, and a yield stress's stall film."""
    s = scene
    law = flow_law(s.fluid)
    if law.linear:
        return _effect("newtonian", f"fluid.model = 'newtonian': the flux -h^3 phi_p grad p / "
                       f"(12 eta) is linear in p (eta = {law.consistency:.3g} Pa s)",
                       viscosity_pa_s=law.consistency)
    mean_psi, _ = film_estimate(s)
    a = equivalent_half_width(mean_psi)
    scale = s.load.nominal_pressure / a
    numbers = {"consistency_pa_sn": law.consistency, "flow_index": law.flow_index,
               "yield_stress_pa": law.yield_stress, "regularization": law.regularization,
               "gradient_scale_pa_m": scale,
               "gradient_floor_pa_m": law.regularization * scale}
    what = law.describe()
    reason = (f"{what}: the exact slot flux q(|grad p|, h), not linear in p; |grad p| "
              f"floored at {law.regularization:g} x p0 / a = {law.regularization * scale:.3g} "
              f"Pa/m (a = sqrt(3 <psi>) = {a:.3g} m)")
    if law.yield_stress > 0:
        stall = stall_separation(s.load.nominal_pressure, law.yield_stress, a)
        numbers["stall_separation_m"] = stall
        reason += (f"; it stops thinning near tau_y a / p0 = {stall:.3g} m (leak "
                   f"{law.regularization:g} x the conductance at yield below it)")
    return _effect(law.model, reason, **numbers)


def closure_effects(scene) -> dict:
    """The contact and flow_factor effects of ``scene`` (see the module docstring).

    Raises:
        SceneError: a named closure the surface model cannot serve, an invalid spectrum or
            profile file, or a pad where nothing drains.
    """
    s = scene
    for name in CLOSURE_EFFECTS:
        given = getattr(s.effects, name)
        if given != "auto":
            check_choice(f"effects.{name}", given, s.surface.model)
    scale = roughness_scale(s.surface)
    mean_psi, u_end = film_estimate(s)
    effects = {}
    for name, choice in zip(CLOSURE_EFFECTS, richest_choices(s.surface.model)):
        given = getattr(s.effects, name)
        numbers = {"smooth_film_at_end_m": u_end, "roughness_scale_m": scale,
                   "drainage_mean_psi_m2": mean_psi}
        if given != "auto":
            effects[name] = _effect(given, "set in the scene", **numbers)
        elif scale is None or choice == "none":
            effects[name] = _effect("none", f"surface.model = {s.surface.model!r}: "
                                    + ("no asperities" if scale is None else
                                       "no roughness spectrum for a flow factor"), **numbers)
        elif u_end > FILM_OVER_ROUGHNESS * scale:
            numbers["film_over_roughness"] = u_end / scale
            effects[name] = _effect("none", f"a smooth film would still be {u_end / scale:.3g}"
                                    f" x the roughness ({scale:.3g} m) at time.end: asperities "
                                    f"never touch (threshold {FILM_OVER_ROUGHNESS:g})", **numbers)
        else:
            numbers["film_over_roughness"] = u_end / scale
            effects[name] = _effect(choice, f"the film reaches the roughness scale "
                                    f"({scale:.3g} m) before time.end", **numbers)
    return effects


def block_effect(scene, closures) -> dict:
    """The block effect: ``closures`` are the scene's decided ones (their contact law sets
    the film where the squeeze-out ends)."""
    s = scene
    mean_psi, u_end = film_estimate(s)
    h0, E = s.rubber.thickness, s.rubber.youngs_modulus
    e_eff = E * (1.0 + mean_psi / h0**2)
    deflection = s.load.nominal_pressure * h0 / e_eff
    u_final = u_end
    if closures.has_normal_stress():
        u_eq = equilibrium_separation(closures.normal_stress, s.load.nominal_pressure)
        if u_eq is not None:
            u_final = max(u_eq, u_end)
    ratio = deflection / u_final
    width = math.sqrt(12.0 * mean_psi)
    moment = s.friction.contact_coefficient * h0 / width if s.sliding.velocity > 0 else 0.0
    numbers = {"effective_modulus_pa": e_eff, "deflection_m": deflection,
               "final_film_m": u_final, "deflection_over_film": ratio,
               "confined_width_over_thickness": width / h0, "friction_moment_ratio": moment}
    if s.effects.block == "elastic" and s.rubber.poisson_ratio <= 0:
        raise SceneError("rubber.poisson_ratio", s.rubber.poisson_ratio,
                         "in (0, 0.5] for effects.block = 'elastic' (the mixed form needs "
                         "a finite 1/lambda)")
    if s.effects.block != "auto":
        return _effect(s.effects.block, "set in the scene", **numbers)
    if ratio > DEFLECTION_OVER_FILM:
        return _effect("compliant", f"the layer deflects p0 h0 / E_eff = {deflection:.3g} m, "
                       f"{ratio:.3g} x the final film (threshold {DEFLECTION_OVER_FILM:g})"
                       + _winkler_limits(width / h0, moment), **numbers)
    return _effect("rigid", f"the layer deflects {deflection:.3g} m, only {ratio:.3g} x the "
                   f"final film (threshold {DEFLECTION_OVER_FILM:g})", **numbers)


def interface_effect(scene, closures) -> dict:
    """The interface effect: a disjoining film's pressure ``Pi`` beside the contact
    (``interface.model``, not an ``auto`` field), off where it stays below
    ``DISJOINING_NEGLIGIBLE`` p0 at the film the squeeze-out ends at; ``closures`` are the
    scene's contact closures (without the interface).

    Raises:
        SceneError: an attractive film (A_H < 0) with nothing to stop it: no contact law, or a
            contact law that never outweighs the attraction (no equilibrium).
    """
    s = scene
    law = interface_law(s.interface)
    if law is None:
        return _effect("none", "interface.model = 'none': no disjoining pressure")
    p0 = s.load.nominal_pressure
    _, u_end = film_estimate(s)
    contact_eq = (equilibrium_separation(closures.contact_pressure, p0)
                  if closures.contact_choice != "none" else None)
    with_film = closures.with_interface(law)
    u_eq = equilibrium_separation(with_film.normal_stress, p0)
    alone = law.equilibrium(p0)
    scale = roughness_scale(s.surface)
    numbers = {"film_equilibrium_m": alone, "equilibrium_m": u_eq,
               "contact_equilibrium_m": contact_eq, "roughness_scale_m": scale,
               "smooth_film_at_end_m": u_end}
    if u_eq is None:
        value = getattr(s.interface, law.strength_field)
        raise SceneError(f"interface.{law.strength_field}", value, "an attractive film needs a contact law that "
                         "outweighs it (surface.model with roughness): nothing stops the film "
                         "at u > 0" if contact_eq is None else "the attraction outweighs the "
                         "contact law at every separation: no equilibrium at u > 0")
    final = max(u_eq, u_end)
    share = abs(float(law.pressure(final))) / p0
    numbers["pressure_over_load_at_end"] = share
    what = law.words()
    if share < DISJOINING_NEGLIGIBLE:
        return _effect("none", f"{what}: |Pi| at the film's end ({final:.3g} m) is only "
                       f"{share:.3g} x p0 (threshold {DISJOINING_NEGLIGIBLE:g})", **numbers)
    where = (f"alone it carries p0 at h_eq = {alone:.3g} m" if alone is not None
             else "it never carries p0 alone")
    end = (f"; the load balance ends at {u_eq:.3g} m"
           + (f" (the asperities alone: {contact_eq:.3g} m)" if contact_eq else ""))
    return _effect(law.model, f"{what}: {where}{end}; |Pi| = {share:.3g} x p0 there",
                   **numbers)


def _winkler_limits(aspect: float, moment: float) -> str:
    """What the reason adds when the Winkler layer is not enough: a block not wider than
    ``WINKLER_ASPECT`` thicknesses, or a friction moment ``mu h0 / L`` above
    ``FRICTION_MOMENT_RATIO``. ``auto`` never picks the 3D block (docs/elastic.md): it is
    named."""
    why = ([f"confined width sqrt(12 <psi>) = {aspect:.3g} h0 <= {WINKLER_ASPECT:g} h0"]
           * (aspect <= WINKLER_ASPECT)
           + [f"friction moment F_x h0 / (F_N L) = {moment:.3g} > {FRICTION_MOMENT_RATIO:g}"]
           * (moment > FRICTION_MOMENT_RATIO))
    if not why:
        return ""
    return ("; the Winkler layer is not enough (" + ", ".join(why) + "): the block bends and "
            "tilts; effects.block = 'elastic' solves the 3D body with the film (docs/elastic.md, "
            "7-40 times the Winkler run's cost)")


SLIDING_KINDS = tuple(SHAPED_GEOMETRIES)
"""Geometry kinds a sliding block may have (those whose blocks have an x extent)."""


def _block_length(g) -> float:
    """The x extent of one of the pad's blocks, m (a kind of ``SLIDING_KINDS``)."""
    (x0, x1), *_ = block_extents(g)
    return x1 - x0


def _closed_x_edges(g) -> list[str]:
    """The pad's x edges that do not drain (a disc drains its whole rim: its
    ``drained_sides`` is the default, all four)."""
    return [side for side in ("x-", "x+") if side not in g.drained_sides]


def _diverging(shape) -> bool:
    """Whether the lower surface rises along +x somewhere (where sliding makes suction)."""
    if shape.kind in ("tilt", "tilt-flat"):
        return shape.rise < 0
    return shape.kind == "crown"


def tilt_effect(scene, block: str) -> dict:
    """The plate's rotation about y: ``held``, or ``free`` with the pivot's x (m, in the
    mesh's coordinates) and the lever arm of the friction, ``rubber.thickness`` (m).

    Raises:
        SceneError: a free tilt on a pad without a block length along x, or a pivot outside
            the blocks' x extent.
    """
    s = scene
    if s.block.tilt == "held":
        return _effect("held", "block.tilt = 'held': the plate stays level")
    g = s.geometry
    if g.kind not in SLIDING_KINDS:
        raise SceneError("block.tilt", "free", "needs geometry.kind = "
                         + " | ".join(SLIDING_KINDS) + f" (not {g.kind!r})")
    extents = block_extents(g)
    lo, hi = extents[0][0], extents[-1][1]
    half = 0.5 * (hi - lo)
    if not abs(s.block.pivot_offset) < half:
        raise SceneError("block.pivot_offset", s.block.pivot_offset,
                         f"must lie inside the blocks: between {-half:g} and {half:g} m")
    pivot = 0.5 * (lo + hi) + s.block.pivot_offset
    return _effect("free", f"block.tilt = 'free': the plate's rotation about y is an unknown, "
                   f"balanced about the pivot at x = {pivot:.4g} m with the friction acting "
                   f"rubber.thickness = {s.rubber.thickness:.3g} m below the plate",
                   pivot_x_m=pivot, plate_length_m=hi - lo, lever_arm_m=s.rubber.thickness)


def sliding_effect(scene, block: str, tilt: str = "held") -> dict:
    """The sliding effect for the decided ``block`` (see the module docstring).

    Raises:
        SceneError: sliding on a pad kind without a block length along x (not simulated
            yet).
    """
    s = scene
    speed, shape, g = s.sliding.velocity, s.geometry.shape, s.geometry
    if speed > 0 and g.kind not in SLIDING_KINDS:
        raise SceneError("sliding.velocity", speed, "needs geometry.kind = "
                         + " | ".join(SLIDING_KINDS) + f" (not {g.kind!r})")
    if speed == 0:
        return _effect("none", "sliding.velocity = 0: the block only squeezes")
    length = _block_length(g)
    numbers = {"velocity_m_s": speed, "start_s": s.sliding.start, "block_length_m": length,
               "sliding_time_scale_s": length / speed}
    closed = _closed_x_edges(g)
    channels = resolves_channels(g)
    if block in ("compliant", "elastic"):
        return _effect("couette", f"{block} block: its gap u(x) follows the pressure and the "
                       "Couette flux (U/2) h e_x advects it; the transient PDE with its flux "
                       f"term is solved (steps on L/U = {length / speed:.3g} s after "
                       "sliding.start)", **numbers)
    if tilt == "free":
        return _effect("couette", "block.tilt = 'free': the plate tilts under the friction's "
                       "moment, so the gap varies along x and the Couette flux has a "
                       "divergence; the transient PDE with its flux term is solved (steps on "
                       f"L/U = {length / speed:.3g} s after sliding.start)", **numbers)
    if not flow_law(s.fluid).linear:
        return _effect("couette", f"fluid.model = {s.fluid.model!r}: the sliding shear and the "
                       "pressure flow share one velocity profile (the coupled slot law, "
                       "docs/rheology.md), so sliding changes the squeeze; the transient PDE "
                       f"with its flux term is solved (steps on L/U = {length / speed:.3g} s "
                       "after sliding.start)", **numbers)
    if shape.kind == "flat" and not channels and not closed:
        return _effect("uniform", "flat rigid block, no resolved channel, x- and x+ drained: "
                       "the Couette flux (U/2) u e_x is divergence-free and leaves where it "
                       "entered, so sliding changes no pressure and no u(t); the cheap method "
                       "stands and sliding adds the Couette shear eta U / u", **numbers)
    why = ", ".join([f"shape {shape.kind!r}"] * (shape.kind != "flat")
                    + ["resolved channels"] * channels
                    + [f"closed {' '.join(closed)} edge(s)"] * bool(closed))
    return _effect("couette", f"{why}: the Couette flux has a divergence, the transient PDE "
                   f"with its flux term is solved (steps on L/U = {length / speed:.3g} s after "
                   "sliding.start)", **numbers)


def cavitation_effect(scene, sliding: str) -> dict:
    """The cavitation effect for the decided ``sliding`` choice (module docstring)."""
    s = scene
    given, p_cav = s.effects.cavitation, s.fluid.cavitation_pressure
    numbers = {"cavitation_pressure_pa": p_cav}
    if sliding == "couette":
        g = s.geometry
        length = _block_length(g)
        if s.load.mode == "gap":
            h = s.load.initial_separation
            rate = s.sliding.velocity / h
            suction = flow_law(s.fluid).apparent_viscosity(rate) * rate * length / h
            scale = f"eta U L / h^2 = {suction:.3g} Pa (h = the held gap {h:.3g} m)"
        else:
            suction = s.load.nominal_pressure
            scale = f"p0 = {suction:.3g} Pa (force control: the film settles where it carries p0)"
        numbers["suction_scale_pa"] = suction
    if given != "auto":
        return _effect(given, "set in the scene", **numbers)
    if sliding != "couette":
        return _effect("none", "no Couette term: the squeeze pressure is positive", **numbers)
    # the friction's moment lowers the leading edge of a free plate, and bends the 3D elastic
    # block's face (its trailing edge lifts: docs/elastic.md)
    diverging = (_diverging(s.geometry.shape) or resolves_channels(s.geometry)
                 or s.block.tilt == "free" or s.effects.block == "elastic")
    if not diverging:
        return _effect("none", "the gap never widens along +x: sliding makes no suction",
                       **numbers)
    if p_cav == 0.0 or suction >= -p_cav:
        numbers["suction_over_cavitation"] = math.inf if p_cav == 0.0 else suction / -p_cav
        return _effect("mass-conserving", f"the gap widens along +x and the suction scale {scale}"
                       f" reaches -cavitation_pressure ({-p_cav:.3g} Pa)", **numbers)
    numbers["suction_over_cavitation"] = suction / -p_cav
    return _effect("none", f"the suction scale {scale} stays below -cavitation_pressure "
                   f"({-p_cav:.3g} Pa)", **numbers)


def method_effect(scene, block: str, sliding: str = "none", tilt: str = "held",
                  rheology: str = "newtonian", cavitation: str = "none") -> dict:
    """The method effect for the decided ``block``, ``sliding``, ``tilt``, ``rheology`` and
    ``cavitation``."""
    m = scene.numerics.method
    if m == "reduced" and cavitation == "mass-conserving":
        raise SceneError("numerics.method", m, "the reduced method has no cavitation (its "
                         "pressure is -(du/dt) psi, never cut off): use 'full' or 'auto' with "
                         "effects.cavitation = 'mass-conserving', or set it to 'none'")
    if m == "reduced" and rheology != "newtonian":
        raise SceneError("numerics.method", m, f"the reduced method needs a Newtonian film "
                         f"(fluid.model = {rheology!r}: the flux is not linear in p); use "
                         "'full' or 'auto'")
    if m == "reduced" and tilt == "free":
        raise SceneError("numerics.method", m, "the reduced method holds the plate level; "
                         "use 'full' or 'auto' with block.tilt = 'free'")
    if m == "reduced" and block in ("compliant", "elastic"):
        raise SceneError("numerics.method", m, "the reduced method needs a rigid block; "
                         "use 'full' or 'auto', or set effects.block = 'rigid'")
    if m == "reduced" and sliding == "couette":
        raise SceneError("numerics.method", m, "the reduced method has no Couette term (a "
                         "shaped block, resolved channels or a closed x edge under sliding); "
                         "use 'full' or 'auto'")
    if m == "reduced" and scene.load.mode == "gap":
        raise SceneError("numerics.method", m, "the reduced method needs load.mode = 'force'; "
                         "use 'full' or 'auto'")
    if m != "auto":
        return _effect(m, "set in the scene")
    if rheology != "newtonian":
        return _effect("full", f"fluid.model = {rheology!r}: the flux q(|grad p|) is not linear "
                       "in p, so the pressure is not -(du/dt) psi and no resistance table "
                       "holds; the transient PDE is solved")
    if sliding == "couette":
        return _effect("full", "the Couette flux has a divergence: the transient PDE is solved")
    if cavitation == "mass-conserving":
        return _effect("full", "effects.cavitation = 'mass-conserving': the film fraction is an "
                       "unknown of the transient PDE (the reduced method has no cavitation)")
    if tilt == "free":
        return _effect("full", "block.tilt = 'free': the plate's rotation is an unknown of the "
                       "transient PDE (the reduced method holds it level)")
    if scene.load.mode == "gap":
        return _effect("full", "load.mode = 'gap': the normal force is the film's pressure "
                       "integral, solved on the mesh")
    if block == "rigid":
        return _effect("reduced", "rigid block: the pressure is -(du/dt) psi_u, so a table of "
                       "the pad's resistance and an ODE in u replace time stepping on the mesh")
    return _effect("full", f"{block} block: u is a field, the transient PDE is solved")


DRAINED_NUMBER = 100.0
"""A channel level whose drainage number exceeds this at the initial film acts as a drain."""


def resolve_levels(scene):
    """The scene with every ``treatment = "auto"`` level decided, and the decisions.

    Rule, coarsest level first: the drainage number ``Lambda = (d/u0)^3 w b / L_c^2`` (the
    channel's conductance over its length L_c to a drain against the block's across its width
    b = pitch - w, at the initial film u0, when the contrast is smallest) above
    ``DRAINED_NUMBER``: drained; else resolved if the mesh stays within
    ``numerics.element_budget``; else homogenized (and finer auto levels absent: one level can
    be homogenized).

    Returns:
        (scene, {"level_1": effect, ...}) with an effect for every level.
    """
    g = scene.geometry
    if not g.levels:
        return scene, {}
    u0 = scene.load.initial_separation
    levels, decisions, homogenized = list(g.levels), {}, None
    length = kind_of(g.kind).channel_run(g)
    for i, lv in enumerate(levels):
        name = f"level_{i + 1}"
        b = lv.pitch - lv.channel_width
        drainage = (lv.channel_depth / u0) ** 3 * lv.channel_width * b / length**2
        numbers = {"drainage_number": drainage, "channel_length_m": length}
        if lv.treatment != "auto":
            decisions[name] = _effect(lv.treatment, "set in the scene", **numbers)
            continue
        if homogenized is not None:
            choice, reason = "absent", (f"finer than the homogenized level {homogenized}: "
                                        "only one level can be homogenized")
        elif drainage > DRAINED_NUMBER:
            choice, reason = "drained", (f"drainage number {drainage:.3g} > "
                                         f"{DRAINED_NUMBER:g}: the channel's pressure stays ~0")
        else:
            trial = [dataclasses.replace(x, treatment="resolved" if x.treatment == "auto"
                                         else x.treatment) if j <= i else
                     dataclasses.replace(x, treatment="absent") for j, x in enumerate(levels)]
            try:
                elements = estimate_elements(dataclasses.replace(g, levels=trial),
                                             scene.numerics)
                numbers["elements_if_resolved"] = elements
                choice, reason = "resolved", (f"drainage number {drainage:.3g} <= "
                                              f"{DRAINED_NUMBER:g}, and resolving it needs "
                                              f"~{elements:,} elements (within the budget)")
            except SceneError:
                choice, reason = "homogenized", (
                    f"drainage number {drainage:.3g} <= {DRAINED_NUMBER:g}, and resolving "
                    f"it would exceed numerics.element_budget "
                    f"({scene.numerics.element_budget:,})")
                homogenized = i + 1
        levels[i] = dataclasses.replace(lv, treatment=choice)
        decisions[name] = _effect(choice, reason, **numbers)
    return dataclasses.replace(scene, geometry=dataclasses.replace(g, levels=levels)), decisions
