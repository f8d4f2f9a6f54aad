"""Plots and markdown reports of studies (matplotlib Figures, files only, no screen)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from .plots import figure, legend_outside, save

METRIC_UNITS = {"s": "s", "m": "m", "": "1"}
"""A metric column's suffix -> the unit shown on a metric plot's axis."""


LINE_STYLES = ("-", "--", ":", "-.")


def case_styles(study, cases) -> dict:
    """Case id -> matplotlib line keywords that tell a study's curves apart: the colour by the
    swept keys that split the cases into the most groups, the line style by the others
    (keys that vary together, as a zip's start and end, count as one)."""
    import matplotlib

    partitions = []
    for k in study.keys:
        values = [repr(c.values[k]) for c in cases]
        order = list(dict.fromkeys(values))
        part = tuple(order.index(v) for v in values)
        if len(order) > 1 and part not in partitions:
            partitions.append(part)
    partitions.sort(key=lambda p: -len(set(p)))
    colour = partitions[0] if partitions else (0,) * len(cases)
    rest = list(zip(*partitions[1:])) if len(partitions) > 1 else [()] * len(cases)
    combos = list(dict.fromkeys(rest))
    groups = max(colour) + 1 if colour else 1
    cmap = matplotlib.colormaps["tab10" if groups <= 10 else "viridis"]
    return {c.case_id: {"color": cmap(colour[i] if groups <= 10 else colour[i] / (groups - 1)),
                        "ls": LINE_STYLES[combos.index(rest[i]) % len(LINE_STYLES)]}
            for i, c in enumerate(cases)}


def plot_histories(histories: dict, path: Path, title: str = "",
                   marks: dict | None = None, styles: dict | None = None) -> None:
    """u(t) and contact(t) of one or more runs on log time, side by side, to a PNG.

    Args:
        histories: label -> dict with ``time_s``, ``separation_m`` and ``contact_fraction``
            (or ``contact_area_ratio``) lists.
        marks: label -> time (s) drawn as vertical dotted lines (e.g. footprint residence).
        styles: label -> line keywords (``case_styles``); None: matplotlib's cycle.
    """
    fig, (ax_u, ax_c) = figure((12, 4.4), ncols=2)
    for label, h in histories.items():
        t, style = h["time_s"], (styles or {}).get(label, {})
        ax_u.loglog(t, h["separation_m"], label=label, **style)
        area = h.get("contact_area_ratio")
        use_area = area is not None and len(area) and not math.isnan(area[-1])
        ax_c.semilogx(t, area if use_area else h["contact_fraction"], label=label, **style)
    if all(all(math.isnan(c) for c in h["contact_fraction"]) for h in histories.values()):
        ax_c.text(0.5, 0.5, "no asperity contact:\nthe surfaces are smooth", ha="center",
                  va="center", transform=ax_c.transAxes)
    ax_u.set(xlabel="time t (s)", ylabel="mean separation u (m)")
    ax_c.set(xlabel="time t (s)", ylabel="contact area A/A0, or load share (1)")
    for ax in (ax_u, ax_c):
        for name, t in (marks or {}).items():
            ax.axvline(t, ls=":", color="k")
            ax.annotate(name, (t, 0.95), xycoords=("data", "axes fraction"), rotation=90,
                        ha="right", va="top", fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    if len(histories) > 1:
        legend_outside(ax_c)
    if title:
        fig.suptitle(title)
    save(fig, path, dpi=110)


def plot_friction(histories: dict, path: Path, title: str = "",
                  styles: dict | None = None) -> None:
    """The friction coefficient against the sliding distance (mm) of every sliding run
    (label -> ``read_timeseries`` columns), one panel, to a PNG; ``styles`` as
    ``plot_histories``'."""
    fig, ax = figure((9, 4.4))
    for label, h in histories.items():
        x = [d * 1e3 for d in h["sliding_distance_m"]]
        ax.plot(x, h["friction_coefficient"], label=label, **(styles or {}).get(label, {}))
    ax.set(xlabel="sliding distance (mm)", ylabel="friction coefficient F_x / F_N (1)",
           xlim=(0, None), ylim=(0, None))
    ax.grid(True, alpha=0.3)
    if len(histories) > 1:
        legend_outside(ax, fontsize=7)
    if title:
        ax.set_title(title, fontsize=9)
    save(fig, path, dpi=110)


def _numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def study_report(study, outdir: Path) -> None:
    """``histories.png``, ``friction.png`` when the cases slide, one ``metric_<column>.png``
    per metric and ``report.md``."""
    from .records import read_timeseries

    with open(outdir / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    by_id = {c.case_id: c for c in study.cases}
    histories, styles = {}, {}
    by_case = case_styles(study, study.cases)
    for r in rows:
        series = outdir / "cases" / r["case_id"] / "timeseries.csv"
        case = by_id.get(r["case_id"])
        if r["status"] == "done" and series.is_file() and case is not None:
            label = case_label(study, case)
            histories[label] = read_timeseries(series, case.scene.load.nominal_pressure)
            styles[label] = by_case[case.case_id]
    if histories:
        plot_histories(histories, outdir / "histories.png", study.title, study.marks, styles)
        sliding = {k: h for k, h in histories.items() if "friction_coefficient" in h}
        if sliding:
            plot_friction(sliding, outdir / "friction.png", study.title, styles)
    for m in study.metrics:
        for key in study.keys:
            pts = [(by_id[r["case_id"]].values[key], float(r[m.column])) for r in rows
                   if r["status"] == "done" and r.get(m.column) not in ("", None)
                   and r["case_id"] in by_id]
            if not pts:
                continue
            # labelled values (e.g. whole surface tables) go on the axis in the study's order
            order = list(dict.fromkeys(c.values[key] for c in study.cases))
            numeric = _numeric(order)
            place = (lambda v: v) if numeric else order.index
            fig, ax = figure((7, 4))
            others = [k for k in study.keys if k != key]
            groups = {}
            for r in rows:
                c = by_id.get(r["case_id"])
                if c is None or r["status"] != "done" or r.get(m.column) in ("", None):
                    continue
                g = case_label(study, c, others)
                groups.setdefault(g, []).append((place(c.values[key]), float(r[m.column])))
            for g, p in groups.items():
                p.sort()
                ax.plot([x for x, _ in p], [y for _, y in p], "o-", label=g or None)
            xs = [place(p[0]) for p in pts]
            if numeric and min(xs) > 0 and max(xs) / min(xs) > 50:
                ax.set_xscale("log")
            if not numeric:  # categories, one tick each, in the study's order
                ax.set_xticks(range(len(order)), [str(v) for v in order], fontsize=8)
                ax.set_xlim(-0.5, len(order) - 0.5)
            elif all(isinstance(v, int) for v in order):  # counts: no half steps
                from matplotlib.ticker import MaxNLocator

                ax.xaxis.set_major_locator(MaxNLocator(integer=True))
            ys = [p[1] for p in pts]
            if min(ys) > 0 and max(ys) / min(ys) > 50:
                ax.set_yscale("log")
            ax.set(xlabel=study.column(key), ylabel=_metric_label(m), title=study.title)
            ax.grid(True, which="both", alpha=0.3)
            if any(groups):
                legend_outside(ax)
            save(fig, outdir / f"metric_{m.column}_vs_{key.replace('.', '_')}.png", dpi=110)
    cols = ["case_id", *study.columns(), *[c for m in study.metrics for c in m.columns],
            "status", "wall_time_s"]
    lines = [f"# {study.title}", "", f"Study file: `{study.path}`; {len(rows)} of "
             f"{len(study.cases)} cases finished, "
             f"{sum(r['status'] == 'done' for r in rows)} done, "
             f"{sum(r['status'] == 'failed' for r in rows)} failed.", "",
             "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r.get(c, "")) for c in cols) + " |")
    failed = [r for r in rows if r["status"] == "failed"]
    if failed:
        lines += ["", "Failed cases:", ""] + [f"- `{r['case_id']}`: {r['reason']}" for r in failed]
    have = {r["case_id"] for r in rows}
    missing = [c for c in study.cases if c.case_id not in have]
    if missing:
        lines += ["", "Missing cases (unfinished or damaged; `--resume` or their shard runs "
                  "them):", ""] + [f"- `{c.case_id}`: " + ", ".join(
                      f"{k} = {_fmt(v)}" for k, v in c.values.items()) for c in missing]
    lines += ["", "Plots: `histories.png` (every case), `friction.png` (the friction against "
              "the sliding distance, when the cases slide), `metric_*.png` (each metric "
              "against each swept value)."]
    (outdir / "report.md").write_text("\n".join(lines) + "\n")


def _metric_label(metric) -> str:
    """A metric's axis label with its unit, from its column's unit suffix (``_s``, ``_m``,
    none for a fraction): ``final_separation_m`` -> ``final_separation (m)``."""
    if metric.column.endswith("_per_m"):
        return f"{metric.column[:-6]} (1/m)"
    name, _, suffix = metric.column.rpartition("_")
    if suffix in METRIC_UNITS and suffix:
        return f"{name} ({METRIC_UNITS[suffix]})"
    return f"{metric.column} (1)"


PREFIXED = {"m": ((1e-6, "um"), (1e-3, "mm"), (1.0, "m")),
            "Pa": ((1.0, "Pa"), (1e3, "kPa"), (1e6, "MPa")),
            "s": ((1e-3, "ms"), (1.0, "s"))}
"""SI units shown with a prefix in legends: (scale, name), the largest scale not above the
value is taken."""


def _shown(v, unit: str) -> str:
    """A swept value for a legend, with its unit and a readable prefix (``6.25 mm``, not
    ``0.00625``); a label or a count as it is."""
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not unit:
        return _fmt(v)
    scale, name = 1.0, unit
    for factor, prefixed in PREFIXED.get(unit, ()):
        if abs(v) >= factor * (1 - 1e-12):
            scale, name = factor, prefixed
    return f"{_fmt(float(v) / scale)} {name}"


def case_label(study, case, keys=None) -> str:
    """``name = value unit, ...`` of a case's swept values (``keys``: those of the study)."""
    def unit(k):
        return "" if k in study.labelled_keys else study.units.get(k, "")

    return ", ".join(f"{k.split('.')[-1]} = {_shown(case.values[k], unit(k))}"
                     for k in (study.keys if keys is None else keys))


def _fmt(v) -> str:
    if isinstance(v, str):
        try:
            v = float(v)
        except ValueError:
            return v
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
