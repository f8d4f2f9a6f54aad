"""The compliant (Winkler) layer sliding after a waiting time (issue 14, docs/sliding.md):
the trapped pocket's clearing distance for three waiting times, the centre-line pressure at
three sliding distances, and the leading-edge suction, in one run.

Scene: tests/compliant_cases.py's strip (25 mm along x, 5 mm wide, drained at x- and x+
only, so nearly 1D; E = 5 MPa, h0 = 6 mm, water, exponential contact u0 = 10 nm, p0 =
0.16 MPa, a 1 mm film at 1e-6 s; the contact law on at every wait), waiting ``start`` s, then sliding at 1 mm/s for 4 L.
The clearing distance is the sliding distance after which the mean film's excess over the
contact equilibrium ``u_eq`` (p_cont(u_eq) = p0) stays below 1 % of its value at the start.
``--tilt free`` lets the plate rotate about its centre (the friction, contact coefficient 1,
acting h0 below the plate) and prints its tilt at the profiles' distances.

    python benchmarks/sliding_compliant.py [--plot docs/sliding_compliant_centre_line.png]
    python benchmarks/sliding_compliant.py --tilt free --waits 10 \
        --plot docs/sliding_compliant_tilt_centre_line.png
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from treadsim.fem import MPI  # noqa: E402 - import order (treadsim.fem)

from compliant_cases import compliant_scene  # noqa: E402
from treadsim.geometry import build_pad  # noqa: E402
from treadsim.physics.closures import equilibrium_separation  # noqa: E402
from treadsim.problem import resolve  # noqa: E402
from treadsim.run import _step_control  # noqa: E402
from treadsim.solvers.structures import film_model, film_setting  # noqa: E402
from treadsim.solvers.integrate import Stats, integrate  # noqa: E402

L, U, P0 = 0.025, 1e-3, 1.6e5
DISTANCES = (0.5 * L, 1.0 * L, 2.0 * L)
"""Sliding distances of the centre-line profiles, m."""


def _scene(start: float, mesh_size: float, lengths: float, tilt: str):
    """The strip waiting ``start`` s, then sliding ``lengths`` L, the plate's ``tilt``."""
    return compliant_scene(sliding={"velocity": U, "start": start}, block={"tilt": tilt},
                           geometry={"kind": "rectangle", "length": "25 mm", "width": "5 mm",
                                     "drained_sides": ["x-", "x+"]},
                           time={"start": 1e-6, "end": start + lengths * L / U,
                                 "outputs": [start + d / U for d in DISTANCES]},
                           effects={"block": "compliant", "contact": "exponential"},
                           numerics={"time_tolerance": 1e-3, "mesh_size": mesh_size})


def problem_effects(tilt: str) -> str:
    """The cavitation decision (choice: reason) of the scene with the plate's ``tilt``."""
    effect = resolve(_scene(10.0, 2.0, 4.0, tilt)).effects["cavitation"]
    return f"{effect['choice']}: {effect['reason']}"


def sliding_run(start: float, mesh_size: float = 2.0, lengths: float = 4.0, tilt="held"):
    """Rows (sliding distance m, mean u m, min p Pa, max p Pa, tilt rad, cavitated area
    ratio), the centre-line profiles {distance: (x m, p Pa)} and u_eq (m) of a wait of
    ``start`` s then ``lengths`` L slid, the plate's tilt ``tilt`` (held | free)."""
    problem = resolve(_scene(start, mesh_size, lengths, tilt))
    s = problem.scene
    pad = build_pad(s.geometry, s.numerics, MPI.COMM_WORLD)
    block = film_model(film_setting(s, problem.closures, problem.effects, pad, []), problem.method,
                      problem.block)
    line = block.centre_line()
    rows, profiles = [], {}

    def on_step(level):
        r = block.row(level)
        rows.append((r["sliding_distance_m"], r["separation_m"], r["min_fluid_pressure_pa"],
                     r["max_fluid_pressure_pa"], r.get("tilt_rad", 0.0),
                     r["cavitated_area_ratio"]))
        if level.output:
            profiles[round(U * (level.t - start), 9)] = (line[:, 0], block.sample(line))

    integrate(block, s.load.initial_separation, s.time.start, s.time.end, s.time.outputs,
              _step_control(s, problem.effects), on_step, Stats())
    return np.array(rows), profiles, equilibrium_separation(problem.closures.contact_pressure,
                                                            P0)


def clearing_distance(rows, u_eq):
    """The sliding distance (m) after which the excess film stays below 1 % of its start."""
    sliding = rows[rows[:, 0] > 0]
    excess = sliding[:, 1] - u_eq
    above = np.nonzero(excess >= 0.01 * excess[0])[0]
    return None if above[-1] == len(sliding) - 1 else sliding[above[-1] + 1, 0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--plot", help="centre-line pressure figure (PNG) of the 10 s wait")
    ap.add_argument("--tilt", choices=("held", "free"), default="held")
    ap.add_argument("--waits", type=float, nargs="+", default=[1.0, 10.0, 100.0])
    args = ap.parse_args()
    print("| wait s | mean u at start um | u_eq um | clearing distance / L | min p before "
          "clearing kPa | min p after kPa |")
    print("|---|---|---|---|---|---|")
    for start in args.waits:
        rows, profiles, u_eq = sliding_run(start, tilt=args.tilt)
        clear = clearing_distance(rows, u_eq)
        sliding = rows[rows[:, 0] > 0]
        before = sliding[sliding[:, 0] < (clear or np.inf)]
        after = sliding[sliding[:, 0] >= (clear or np.inf)]
        print(f"| {start:g} | {sliding[0, 1] * 1e6:.3g} | {u_eq * 1e6:.3g} | "
              f"{'-' if clear is None else f'{clear / L:.2f}'} | {before[:, 2].min() / 1e3:.3g} "
              f"| {after[:, 2].min() / 1e3 if len(after) else float('nan'):.3g} |")
        if start == 10.0:
            kept, kept_rows = profiles, rows
    print("cavitation:", problem_effects(args.tilt))
    for d, (x, p) in sorted(kept.items()):
        i = int(np.nanargmax(p))
        row = kept_rows[np.argmin(np.abs(kept_rows[:, 0] - d))]
        print(f"profile at {d / L:.1f} L: peak {p[i] / 1e3:.4g} kPa at x = {x[i] * 1e3:.3g} mm, "
              f"min {np.nanmin(p) / 1e3:.3g} kPa, tilt {row[4]:.3g} rad, cavitated "
              f"{row[5]:.3g}; p at x = "
              + ", ".join(f"{x[j] * 1e3:.1f} mm: {p[j] / 1e3:.3g}" for j in
                          np.linspace(0, len(x) - 1, 9).astype(int)) + " kPa")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        for d, (x, p) in sorted(kept.items()):
            ax.plot(x * 1e3, p / 1e3, label=f"slid {d * 1e3:.1f} mm ({d / L:.1f} L)")
        ax.set_xlabel("x along the centre line (mm), substrate moving to +x")
        ax.set_ylabel("fluid pressure p (kPa)")
        ax.set_title(f"compliant layer, 10 s wait, 1 mm/s, tilt {args.tilt}")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)


if __name__ == "__main__":
    main()
