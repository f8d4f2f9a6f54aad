"""The plots as Figures (issue 12, item 15): axes, equilibrium lines, reference rungs, legends
clear of the curves, and no pyplot state."""

import subprocess
import sys

import numpy as np
import pytest

from treadsim.outputs.plots import pareto_figure, run_figures
from treadsim.outputs.surface_report import surface_figures


def _drawn(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    return fig


def _covered(ax) -> int:
    """How many plotted data points of the curves lie under the axes' legend box."""
    box = ax.get_legend().get_window_extent()
    n = 0
    for line in ax.get_lines():
        xy = line.get_xydata()
        if len(xy) < 3:  # an axhline/axvline or a marker
            continue
        pts = line.get_transform().transform(xy)
        n += int(np.sum((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0)
                        & (pts[:, 1] < box.y1)))
    return n


def _rows():
    """u(t) of eq. (10) towards 1 um and a contact rising to 0.3: a squeeze-out's shape."""
    t = np.geomspace(1e-6, 1e4, 80)
    u = 1e-6 + 1e-4 / np.sqrt(1 + t / 1e-2)
    area = 0.3 * (1 - np.exp(-t / 1e2))
    return [{"time_s": a, "separation_m": b, "contact_area_ratio": c,
             "contact_load_share": c} for a, b, c in zip(t, u, area)]


def test_item15_run_plots_draw_the_equilibrium_and_keep_legends_off_the_curves():
    eq = {"separation_m": 1e-6, "contact_area_ratio": 0.3, "contact_load_share": 1.0}
    figs = run_figures(_rows(), True, eq)
    for name, level in (("separation.png", 1e-6), ("contact.png", 0.3)):
        ax = _drawn(figs[name]).axes[0]
        flat = [ln for ln in ax.get_lines() if np.ptp(ln.get_ydata()) == 0]
        assert [float(ln.get_ydata()[0]) for ln in flat] == [level], name
        assert ax.get_xscale() == "log" and "(s)" in ax.get_xlabel()
        assert "(" in ax.get_ylabel()  # a unit
        assert _covered(ax) == 0, name


def test_item15_contact_pressure_has_a_log_separation_axis_and_the_equilibrium():
    u = np.geomspace(1e-9, 1e-4, 200)
    p = 1e6 * np.exp(-u / 3e-6)
    data = {"u": u, "p": p, "area": None, "phi": np.ones_like(u), "effective_modulus": 6.7e6,
            "contact": "exponential", "flow_factor": "none",
            "equilibrium": {"separation_m": 5e-6, "nominal_pressure_pa": 1.6e5}}
    ax = _drawn(surface_figures(data)["contact_pressure.png"]).axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert any(np.ptp(ln.get_xdata()) == 0 and ln.get_xdata()[0] == 5e-6
               for ln in ax.get_lines())
    assert _covered(ax) == 0


def test_item15_pareto_shows_the_reference_rung_with_readable_ticks():
    ladder = {"numerics.mesh_size": [2.0, 1.0, 0.5]}
    rows = [{"choice": "numerics.mesh_size", "value": v, "wall_time_s": w,
             "u_max_rel_error": e} for v, w, e in ((2.0, 1.1, 3e-3), (1.0, 2.0, 8e-4),
                                                   (0.5, 5.5, 0.0))]
    ax = _drawn(pareto_figure(ladder, rows, "t")).axes[0]
    assert "numerics.mesh_size = 0.5 (reference)" in \
        [t.get_text() for t in ax.get_legend().get_texts()]
    star = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
    assert len(star) == 1 and star[0].get_xdata()[0] == 5.5
    # the wall times span 0.7 decades: more than one labelled tick on the time axis
    labels = [t.get_text() for t in ax.xaxis.get_ticklabels(minor=True) if t.get_text()] + \
        [t.get_text() for t in ax.xaxis.get_ticklabels() if t.get_text()
         and ax.get_xlim()[0] <= t.get_position()[0] <= ax.get_xlim()[1]]
    assert len(labels) >= 2, labels


def test_item15_plots_leave_pyplot_alone():
    """A notebook's pyplot and backend are untouched by treadsim's plots."""
    code = ("import sys, matplotlib; matplotlib.use('svg'); "
            "from treadsim.outputs.plots import run_figures, save; "
            "import tests.test_plots as t; figs = run_figures(t._rows(), True); "
            "save(figs['contact.png'], sys.argv[1]); "
            "assert 'matplotlib.pyplot' not in sys.modules; "
            "assert matplotlib.get_backend() == 'svg'")
    pytest.importorskip("matplotlib")
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        r = subprocess.run([sys.executable, "-c", code, f"{tmp}/c.png"], capture_output=True,
                           text=True, cwd=__file__.rsplit("/tests/", 1)[0])
        assert r.returncode == 0, r.stderr
        with open(f"{tmp}/c.png", "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"


def test_a_film_without_contact_draws_no_contact_plot_and_friction_marks_its_values():
    """Issue 23, items 17-18: no empty contact.png for a smooth pair; friction.png marks the
    break-loose value, the value at the end, the distance to it and the wait, and the time
    plots mark the start of sliding."""
    rows = [r | {"contact_area_ratio": None, "contact_load_share": 0.0} for r in _rows()]
    assert set(run_figures(rows, False)) == {"separation.png"}
    t = [r["time_s"] for r in _rows()]
    start = 10.0
    slid = [r | {"sliding_distance_m": max(0.0, 1e-3 * (tt - start)),
                 "friction_coefficient": 0.5 - 0.3 * np.exp(-max(0.0, tt - start) / 5)}
            for r, tt in zip(_rows(), t)]
    sliding = {"start_s": start, "steady": {"friction_coefficient": 0.5},
               "distance_to_steady_friction_m": 0.0088, "steady_reached": True}
    figs = run_figures(slid, True, None, sliding)
    ax = _drawn(figs["friction.png"]).axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    first = next(r["friction_coefficient"] for r in slid if r["sliding_distance_m"] > 0)
    assert f"break-loose {first:.3g}" in labels
    assert "at the end 0.5" in labels and any("8.8 mm" in lb for lb in labels)
    assert "10 s wait" in ax.get_title()
    ax = _drawn(figs["separation.png"]).axes[0]
    assert any(ln.get_xdata()[0] == start for ln in ax.get_lines()
               if np.ptp(ln.get_xdata()) == 0)


def test_study_curves_are_told_apart_by_colour_for_one_axis_and_line_style_for_the_other():
    """Issue 23, item 18: in the glycerol protocol study (zip of count, length, block, start
    and end) the colour follows the wait (the axis with the most groups), the line style the
    block and its count; keys that vary together count as one axis."""
    from conftest import ROOT
    from treadsim.outputs.report import case_styles
    from treadsim.study import load_study

    study = load_study(ROOT / "studies" / "sliding_glycerol.toml")
    styles = case_styles(study, study.cases)
    by = {}
    for c in study.cases:
        key = (c.values["geometry.count"], c.values["effects.block"], c.values["sliding.start"])
        by[key] = styles[c.case_id]
    starts = sorted({k[2] for k in by})
    blocks = sorted({k[:2] for k in by})
    assert len({by[(*b, s)]["color"] for b in blocks for s in starts[:1]}) == 1
    assert len({by[(*blocks[0], s)]["color"] for s in starts}) == len(starts) == 4
    assert len({by[(*b, starts[0])]["ls"] for b in blocks}) == len(blocks) == 4
    assert len({by[(*blocks[0], s)]["ls"] for s in starts}) == 1
