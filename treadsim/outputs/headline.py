"""The two lines ``treadsim run`` and ``treadsim surface`` print on success, from summary.json:
the milestones reached, and the equilibrium (the squeezed-out state) against the end state."""

from __future__ import annotations


def _at(seconds) -> str:
    return "not reached" if seconds is None else f"at {seconds:.3g} s"


def _contact(state: dict, measure: str) -> str:
    if measure == "area_ratio" and state.get("contact_area_ratio") is not None:
        return f"A/A0 = {state['contact_area_ratio']:.3g}"
    share = state.get("contact_load_share")
    return "no contact" if share is None else f"load share {share:.3g}"


def run_headline(summary: dict) -> list[str]:
    """Milestones (arrival times at the separations and at 50 %/90 % of the equilibrium
    contact) and the equilibrium against the state at ``time.end``."""
    ms = summary.get("milestones", {})
    parts = [f"u = {float(k):.3g} m {_at(v)}" for k, v in ms.get("separation", {}).items()]
    fractions = ms.get("contact_fraction_of_equilibrium") or {}
    if fractions:
        parts.append(" / ".join(f"{float(k):.0%}" for k in fractions) + " of the equilibrium "
                     "contact " + " / ".join(_at(v) for v in fractions.values()))
    measure = summary.get("contact_measure", "load_share")
    final = summary.get("final", {})
    end = (f"at t = {final.get('time_s', float('nan')):.3g} s: "
           f"u = {final.get('separation_m', float('nan')):.3g} m, {_contact(final, measure)}")
    eq = summary.get("equilibrium")
    if eq:
        film = eq.get("disjoining_load_share")
        carried = f", the disjoining film {film:.3g}" if film else ""
        second = (f"equilibrium: u = {eq['separation_m']:.3g} m, {_contact(eq, measure)}"
                  f"{carried}; " + end)
    else:
        second = "equilibrium: none (no contact law: the film thins without end); " + end
    status = summary.get("status", "completed")
    if status != "completed":
        second += f" ({status})"
    return ["milestones: " + ("; ".join(parts) or "none requested"), second]


def surface_headline(summary: dict) -> list[str]:
    """The closures chosen, and the equilibrium at the scene's nominal pressure."""
    first = f"closures: contact {summary.get('contact')}, flow factor " \
            f"{summary.get('flow_factor')}"
    if summary.get("u0_m") is not None:
        first += f"; u0 = {summary['u0_m']:.3g} m"
    if summary.get("beta") is not None:
        first += f", beta = {summary['beta']:.3g}"
    eq = summary.get("equilibrium") or {}
    if eq.get("separation_m") is None:
        return [first, "equilibrium: none (no contact law)"]
    area = eq.get("contact_area_ratio")
    return [first, f"equilibrium at p0 = {eq['nominal_pressure_pa']:.3g} Pa: "
                   f"u = {eq['separation_m']:.3g} m"
                   + ("" if area is None else f", A/A0 = {area:.3g}")]
