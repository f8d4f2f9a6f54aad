"""PNG plots through matplotlib's object API: a ``Figure`` per plot, no pyplot state and no
global backend switch, so treadsim's plots can be made inside a notebook without changing it.

Here: the run's ``separation.png`` and ``contact.png`` (with the equilibrium drawn), and the
convergence ladder's ``pareto.png``. The study and surface plots are in ``report`` and
``surface_report``; they use ``figure`` and ``save`` from here.
"""

from __future__ import annotations

from pathlib import Path


def figure(figsize=(5.5, 4.0), **subplots):
    """A new ``Figure`` (constrained layout) and its axes."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(**subplots)


def save(fig, path: Path, dpi: int = 120) -> None:
    """Write ``fig`` as a PNG (Agg, whatever backend the session uses)."""
    fig.savefig(path, dpi=dpi)


def log_ticks(axis) -> None:
    """Decade ticks labelled 10^k on a log axis; on an axis shorter than two decades the
    minor ticks at 2 and 5 x 10^k are labelled too (as plain numbers)."""
    import math

    from matplotlib.ticker import FuncFormatter, LogFormatterSciNotation, LogLocator

    def minor(x, _pos):
        lo, hi = sorted(axis.get_view_interval())
        if lo <= 0 or math.log10(hi / lo) >= 2:
            return ""
        mantissa = x / 10 ** math.floor(math.log10(x) + 1e-9)
        return f"{x:g}" if round(mantissa) in (2, 5) else ""

    axis.set_major_locator(LogLocator(base=10, numticks=12))
    axis.set_major_formatter(LogFormatterSciNotation())
    axis.set_minor_locator(LogLocator(base=10, subs=range(2, 10), numticks=12))
    axis.set_minor_formatter(FuncFormatter(minor))


def legend_outside(ax, **kw) -> None:
    """A legend to the right of the axes, where it covers no curve."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                  fontsize=kw.pop("fontsize", 7), **kw)


def contact_measure(row: dict, has_area: bool) -> float:
    """A/A0 when the surface gives an area, else the load share."""
    return row["contact_area_ratio"] if has_area else row["contact_load_share"]


def run_figures(rows: list[dict], has_area: bool, equilibrium: dict | None = None,
                sliding: dict | None = None) -> dict:
    """``{"separation.png": Figure, "contact.png": Figure}`` of a run on log time, with the
    equilibrium (``run_output.equilibrium``: separation and contact) as a dashed line and the
    start of sliding as a dotted one, and ``friction.png`` for a sliding block (``sliding``:
    summary.json's section, for its break-loose and end values, the distance to steady
    friction and the wait); no ``contact.png`` where nothing but the fluid carries load;
    empty with fewer than two rows."""
    if len(rows) < 2:
        return {}
    t = [r["time_s"] for r in rows]
    start = sliding.get("start_s") if sliding else None
    fig_u, ax = figure((5.5, 3.8))
    ax.loglog(t, [r["separation_m"] for r in rows], label="u(t)")
    if equilibrium:
        ax.axhline(equilibrium["separation_m"], color="0.4", ls="--",
                   label=f"equilibrium u = {equilibrium['separation_m']:.3g} m")
    _mark_start(ax, start)
    ax.set(xlabel="time t (s)", ylabel="mean separation u (m)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    figs = {"separation.png": fig_u}
    contact = [contact_measure(r, has_area) for r in rows]
    if any(c for c in contact):
        figs["contact.png"] = _contact_figure(t, contact, has_area, equilibrium, start)
    moving = [r for r in rows if r.get("sliding_distance_m") and
              r.get("friction_coefficient") is not None]
    if len(moving) >= 2:  # a sliding block: friction against the distance slid
        figs["friction.png"] = _friction_figure(moving, sliding or {})
    return figs


def _mark_start(ax, start) -> None:
    """A dotted vertical line at ``sliding.start`` (s), when the run slides after a wait."""
    if start:
        ax.axvline(start, color="0.5", ls=":", label=f"sliding starts, t = {start:g} s")


def _contact_figure(t, contact, has_area: bool, equilibrium, start):
    fig_c, ax = figure((5.5, 3.8))
    ax.semilogx(t, contact, label="contact(t)")
    if equilibrium:
        level = equilibrium["contact_area_ratio"] if has_area else \
            equilibrium["contact_load_share"]
        if level is not None:
            ax.axhline(level, color="0.4", ls="--", label=f"equilibrium {level:.3g}")
    _mark_start(ax, start)
    ax.set(xlabel="time t (s)",
           ylabel="contact area A/A0 (1)" if has_area else "contact load share (1)")
    ax.set_ylim(bottom=0)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    return fig_c


def _friction_figure(moving: list[dict], sliding: dict):
    """Friction against the distance slid, with its break-loose value (the first sliding
    row), its value at the end and, where reached, the distance to steady friction."""
    fig, ax = figure((5.5, 3.8))
    d = [r["sliding_distance_m"] * 1e3 for r in moving]
    mu = [r["friction_coefficient"] for r in moving]
    ax.plot(d, mu, label="friction")
    ax.plot(d[0], mu[0], "o", color="C1", label=f"break-loose {mu[0]:.3g}")
    end = (sliding.get("steady") or {}).get("friction_coefficient")
    if end is not None:
        ax.axhline(end, color="0.4", ls="--", label=f"at the end {end:.3g}")
    reach = sliding.get("distance_to_steady_friction_m")
    if reach is not None and sliding.get("steady_reached", True):
        ax.axvline(reach * 1e3, color="C2", ls=":",
                   label=f"within 5 % of it after {reach * 1e3:.3g} mm")
    wait = sliding.get("start_s")
    ax.set(xlabel="sliding distance (mm)", ylabel="friction coefficient F_x / F_N (1)",
           ylim=(0, None))
    if wait is not None:
        ax.set_title(f"after a {wait:g} s wait", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    return fig


def run_plots(outdir: Path, rows: list[dict], has_area: bool,
              equilibrium: dict | None = None, sliding: dict | None = None) -> None:
    """The figures of ``run_figures`` in ``outdir`` (nothing before a first step)."""
    for name, fig in run_figures(rows, has_area, equilibrium, sliding).items():
        save(fig, Path(outdir) / name)


def pareto_figure(ladder: dict, rows: list[dict], title: str):
    """Error of u(t) against wall time per choice; each ladder's reference rung (its last,
    error 0 by definition) is a star on the bottom edge at its wall time."""
    from matplotlib.transforms import blended_transform_factory

    fig, ax = figure((7.5, 4.5))
    on_bottom = blended_transform_factory(ax.transData, ax.transAxes)
    for i, key in enumerate(ladder):
        colour = f"C{i}"
        mine = [r for r in rows if r["choice"] == key]
        pts = [(r["wall_time_s"], r["u_max_rel_error"], r["value"]) for r in mine
               if r["u_max_rel_error"] > 0]
        if pts:
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", color=colour, label=key)
            for x, y, v in pts:
                ax.annotate(str(v), (x, y), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
        ref = next((r for r in mine if r["value"] == ladder[key][-1]), None)
        if ref is not None:
            ax.plot([ref["wall_time_s"]], [0.0], "*", ms=11, color=colour, clip_on=False,
                    transform=on_bottom, label=f"{key} = {ref['value']} (reference)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    log_ticks(ax.xaxis)
    log_ticks(ax.yaxis)
    ax.set(xlabel="wall time (s)", ylabel="max relative error of u(t) (1)", title=title)
    ax.grid(True, which="both", alpha=0.3)
    legend_outside(ax)
    return fig

