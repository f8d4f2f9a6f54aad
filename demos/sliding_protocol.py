# # The sliding protocol: friction against sliding distance
#
# The paper's section 4.1 loads a rubber block on a wet tile, waits, then slides the tile at
# 1 mm/s and records the friction coefficient against the distance slid. This demo runs that
# protocol for Block1 (25 x 50 mm, 6 mm of 5 MPa rubber) in glycerol after a 10 s wait, on the
# rigid block of the paper's eq. (6) and a shortened slide, and prints the friction metrics.
#
# Run it with `python demos/sliding_protocol.py` (about ten seconds).

# %%
from pathlib import Path

import numpy as np

import treadsim

SCENES = Path(__file__).resolve().parent.parent / "studies" / "scenes"

# %% [markdown]
# The ready scene, with two overrides as `treadsim run --set` takes them: a 20 mm slide
# after the 10 s wait (the tile moves at 1 mm/s) and a coarser mesh.

# %%
scene = treadsim.load_scene(SCENES / "protocol_block1.toml",
                            ['time.end="30 s"', "numerics.mesh_size=2"])
result = treadsim.run(scene)
series, sliding = result.series, result.summary["sliding"]

# %% [markdown]
# The friction coefficient is the contact shear `mu_c p_cont A` plus the film's drag, over
# the normal force (`physics/friction.py`); it rises as sliding and time drain the film.

# %%
distance = series["sliding_distance_m"]
mu = series["friction_coefficient"]
moving = np.isfinite(mu) & (distance > 0)
for d in (1e-3, 5e-3, 10e-3, 20e-3):
    print(f"after {d * 1e3:4.0f} mm: mu = {np.interp(d, distance[moving], mu[moving]):.3f}")
print(f"friction at the end {sliding['steady']['friction_coefficient']:.3f}")
# force control: the plate carries p0 A throughout
worst = np.max(np.abs(series["normal_force_n"][moving] / (0.16e6 * 25e-3 * 50e-3) - 1))
print(f"normal force against p0 A on every sliding row: worst relative difference {worst:.1e}")
