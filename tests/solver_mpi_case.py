"""Run a rigid film on a stand-in pad and print its levels as JSON (serial or mpiexec)."""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from solver_standin import exponential_closures, rectangle_pad, run_film  # noqa: E402

from treadsim.fem import MPI  # noqa: E402

pad = rectangle_pad(10e-3, 20e-3, 16, drained=("x-", "x+", "y-"))
film, levels, stats = run_film(pad, exponential_closures(0.3, 2e-6, 6.7e6), t_end=1e4,
                               outputs=[1.0, 10.0])
if MPI.COMM_WORLD.rank == 0:
    print(json.dumps({"t": [lv.t for lv in levels], "u": [lv.u for lv in levels],
                      "outflow": [lv.outflow for lv in levels], "log": stats.step_log,
                      "pressure": film.mean_block_pressure()}))
else:
    film.mean_block_pressure()
