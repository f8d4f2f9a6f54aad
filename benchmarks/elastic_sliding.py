"""The 3D elastic block sliding after the wait, beside the Winkler layer (issue 17, Fig. 1(b);
docs/elastic.md "Sliding"): the paper's protocol scenes, in one run per block and model.

Scenes: studies/scenes/protocol_block1.toml (one 25 x 50 mm block) and protocol_block4.toml
(four 6.25 x 50 mm blocks, 2 mm drained channels): 6 mm of 5 MPa rubber in glycerol on the
tile (Persson contact), p0 = 0.16 MPa, 10 s wait, then 1 mm/s over 55 mm, contact coefficient
0.5. For each of ``effects.block = elastic`` and ``compliant`` (the same mesh) it prints:

- the friction at the onset (break-loose), at the end, and the distance to steady friction
  (``treadsim.outputs.run_output.friction_metrics``, the run summary's definition);
- the lowest fluid pressure over the slide and where (x), to answer whether the block sucks;
- the centre-line pressure and separation at three sliding distances (the separation shows
  the sub-blocks' tilt: the leading edge pressed down under the friction).

A full film (``effects.cavitation = "none"``, named: ``auto`` gives the sliding elastic block
mass-conserving cavitation), so that the suction shows unclipped. Coarse by default:
``numerics.mesh_size`` 2 (the pad's graded sizes doubled; the body is the same layout extruded
in 4 P2 layers), ``numerics.time_tolerance`` 1e-3,
``numerics.coupling_tolerance`` 1e-4.

    python benchmarks/elastic_sliding.py --block 4 --plot docs/elastic_sliding_block4.png
    python benchmarks/elastic_sliding.py --block 1 --plot docs/elastic_sliding_block1.png

(``--save FILE`` keeps the runs' numbers, ``--load FILE`` prints and plots them again.)
"""

import argparse
import pickle
import time
from pathlib import Path

import numpy as np

from treadsim.fem import MPI  # noqa: F401 - import order (treadsim.fem)

from treadsim.geometry import build_pad  # noqa: E402
from treadsim.outputs.run_output import friction_metrics  # noqa: E402
from treadsim.problem import resolve  # noqa: E402
from treadsim.run import _step_control  # noqa: E402
from treadsim.solvers.structures import film_model, film_setting  # noqa: E402
from treadsim.scene import load_scene  # noqa: E402
from treadsim.solvers.integrate import Stats, integrate  # noqa: E402

SCENES = Path(__file__).resolve().parent.parent / "studies" / "scenes"
DISTANCES = {1: (2e-3, 10e-3, 40e-3), 4: (0.5e-3, 3e-3, 15e-3)}
"""Sliding distances of the centre-line profiles per pad, m (Block1: 0.08, 0.4, 1.6 L;
Block4: 0.08, 0.5, 2.4 L)."""
PAPER_DISTANCE = {1: 35e-3, 4: 10e-3}
"""The paper's distance to steady friction (glycerol, section 4.1), m."""


def sliding_run(pad_number: int, block: str, mesh_size: float, slide: float):
    """One run: rows (distance m, mu, min p Pa, x of min p m), the profiles {distance: (x m,
    p Pa, u m)}, the wall time s and the block model's facts."""
    path = SCENES / f"protocol_block{pad_number}.toml"
    coarse = [f"effects.block={block}", "effects.cavitation=none",
              f"numerics.mesh_size={mesh_size}",
              "numerics.time_tolerance=1e-3", "numerics.coupling_tolerance=1e-4"]
    given = load_scene(path, coarse)
    start, speed = given.sliding.start, given.sliding.velocity
    outputs = ", ".join(repr(start + d / speed) for d in DISTANCES[pad_number])
    scene = load_scene(path, coarse + [f"time.end={start + slide / speed}",
                                       f"time.outputs=[{outputs}]"])
    problem = resolve(scene)
    s = problem.scene
    wall = time.perf_counter()
    pad = build_pad(s.geometry, s.numerics, MPI.COMM_WORLD)
    model = film_model(film_setting(s, problem.closures, problem.effects, pad, []), problem.method,
                      problem.block)
    line = model.centre_line(401)
    x_nodes = model.Vu.tabulate_dof_coordinates()[:, 0]
    rows, profiles = [], {}

    def on_step(level):
        r = model.row(level)
        p = model.p0 * model.P.x.array
        i = int(np.argmin(p))
        rows.append((r["sliding_distance_m"], r["friction_coefficient"], float(p[i]),
                     float(x_nodes[i])))
        print(f"{block} t {level.t:.6g} s, slid {rows[-1][0] * 1e3:.4g} mm, mu {rows[-1][1]}, "
              f"min p {rows[-1][2] / 1e3:.4g} kPa at x = {rows[-1][3] * 1e3:.3g} mm", flush=True)
        if level.output:
            profiles[round(speed * (level.t - start), 9)] = (
                line[:, 0], model.sample(line), model.sample_function(model.u_field, line))

    integrate(model, s.load.initial_separation, s.time.start, s.time.end, s.time.outputs,
              _step_control(s, problem.effects), on_step, Stats())
    return rows, profiles, time.perf_counter() - wall, model.facts(), model.dofs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--block", type=int, choices=(1, 4), default=4, help="Block1 or Block4")
    ap.add_argument("--mesh-size", type=float, default=2.0)
    ap.add_argument("--slide", type=float, default=55e-3, help="sliding distance, m")
    ap.add_argument("--plot", help="figure (PNG): separation, pressure, friction")
    ap.add_argument("--models", nargs="+", choices=("elastic", "compliant"),
                    default=["elastic", "compliant"], help="the models, run in this order")
    ap.add_argument("--save", help="keep the runs' numbers in this file (pickle)")
    ap.add_argument("--load", help="print and plot the runs kept by --save, without solving")
    args = ap.parse_args()
    results = {}
    if args.load:
        with open(args.load, "rb") as f:
            runs = pickle.load(f)
    else:
        runs = {}
        for block in args.models:  # kept after each model
            runs[block] = sliding_run(args.block, block, args.mesh_size, args.slide)
            if args.save:
                with open(args.save, "wb") as f:
                    pickle.dump(runs, f)
    for block, (rows, profiles, wall, facts, dofs) in runs.items():
        results[block] = rows, profiles
        sliding = [r for r in rows if r[0] > 0]
        m = friction_metrics([r[0] for r in sliding], [r[1] for r in sliding])
        low = min(sliding, key=lambda r: r[2])
        coupling = facts.get("elastic", {})
        print(f"Block{args.block} {block}: {dofs} unknowns, wall {wall:.0f} s"
              + (f", coupling {coupling['coupling_iterations']} iterations over {len(rows)} "
                 f"levels (max {coupling['max_coupling_iterations']}, back-offs "
                 f"{coupling['coupling_backoffs']})" if coupling else ""))
        steady = m["distance_to_steady_friction_m"]
        print(f"  friction: break-loose {m['break_loose_friction_coefficient']:.4g}, at "
              f"{sliding[-1][0] * 1e3:.0f} mm {m['friction_coefficient']:.4g}, distance to steady "
              + (f"{steady * 1e3:.3g} mm" if m["steady_reached"] else "not reached") + " (paper "
              f"{PAPER_DISTANCE[args.block] * 1e3:.0f} mm); lowest fluid pressure "
              f"{low[2] / 1e3:.4g} kPa at x = {low[3] * 1e3:.3g} mm, slid {low[0] * 1e3:.3g} mm")
        for d, (x, p, u) in sorted(profiles.items()):
            keep = np.isfinite(p)
            picks = np.flatnonzero(keep)[np.linspace(0, keep.sum() - 1, 9).astype(int)]
            print(f"  at {d * 1e3:g} mm: min p {np.nanmin(p) / 1e3:.4g} kPa, max p "
                  f"{np.nanmax(p) / 1e3:.4g} kPa; p (kPa) at x (mm) "
                  + ", ".join(f"{x[j] * 1e3:.1f}: {p[j] / 1e3:.3g}" for j in picks)
                  + "; u (um) " + ", ".join(f"{u[j] * 1e6:.3g}" for j in picks))
    if args.plot:
        _plot(results, args.block, args.plot)


def _plot(results: dict, pad_number: int, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 10))
    colours = ("tab:blue", "tab:orange", "tab:green")
    for block, style in (("elastic", "-"), ("compliant", "--")):
        if block not in results:
            continue
        rows, profiles = results[block]
        label = "3D elastic" if block == "elastic" else "Winkler"
        for (d, (x, p, u)), colour in zip(sorted(profiles.items()), colours):
            axes[0].plot(x * 1e3, u * 1e6, style, color=colour,
                         label=f"{label}, {d * 1e3:g} mm slid")
            axes[1].plot(x * 1e3, p / 1e3, style, color=colour,
                         label=f"{label}, {d * 1e3:g} mm slid")
        sliding = np.array([(r[0], r[1]) for r in rows if r[0] > 0 and r[1] is not None])
        axes[2].plot(sliding[:, 0] * 1e3, sliding[:, 1], style, color="k", label=label)
    axes[0].set_ylabel("separation u on the centre line (um)")
    axes[0].set_yscale("log")
    axes[1].set_ylabel("fluid pressure on the centre line (kPa)")
    axes[1].axhline(0.0, color="grey", lw=0.5)
    for ax in axes[:2]:
        ax.set_xlabel("x (mm), sliding along +x: the leading edge is at the left")
        ax.legend(fontsize=7)
    axes[2].axvline(PAPER_DISTANCE[pad_number] * 1e3, color="grey", ls=":",
                    label="paper: distance to steady friction")
    axes[2].set_xlabel("sliding distance (mm)")
    axes[2].set_ylabel("friction coefficient")
    axes[2].legend(fontsize=8)
    fig.suptitle(f"Block{pad_number} in glycerol, 10 s wait, then 1 mm/s: 3D elastic block "
                 "against the Winkler layer")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
