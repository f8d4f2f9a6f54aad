# # A custom scene: a disc on a wetting film
#
# A scene built in Python from parts the ready scenes do not combine: a disc-shaped pad
# (Stefan's squeeze film, `du/dt = -2 u^3 p0 / (3 eta R^2)`) whose fluid wets both surfaces
# and leaves a van der Waals film that the load cannot squeeze out: it stops at
# `h_eq = (A_H / (6 pi p0))^(1/3)` (docs/model.md).
#
# Run it with `python demos/custom_scene.py` (a few seconds).

# %%
import math

import treadsim
from treadsim.problem import resolve
from treadsim.scene import scene_from_dict

# %%
R, eta, p0, A = 5e-3, 1e-3, 1e5, 1e-19
scene = scene_from_dict({
    "geometry": {"kind": "disc", "radius": R},
    "fluid": {"viscosity": eta},
    "interface": {"model": "van-der-waals", "hamaker_constant": A},
    "load": {"nominal_pressure": p0, "initial_separation": "1 um"},
    "time": {"end": "1e5 s", "milestones": ["100 nm"]},
    "effects": {"block": "rigid"},
})

# %% [markdown]
# What the effect rules make of it, before anything is solved (`treadsim plan` prints the
# same): the interface effect says where the film stops.

# %%
print(resolve(scene).effects["interface"]["reason"])

# %%
result = treadsim.run(scene)
h_eq = (A / (6 * math.pi * p0)) ** (1 / 3)
u_end = result.series["separation_m"][-1]
print(f"final film {u_end:.4g} m; h_eq = {h_eq:.4g} m; relative difference "
      f"{abs(u_end / h_eq - 1):.2e}")
t = result.summary["milestones"]["separation"]["1e-07"]
stefan = 3 * eta * R**2 / (4 * p0) * (1 / 100e-9**2 - 1 / 1e-6**2)  # Pi is tiny at 100 nm
print(f"u = 100 nm at {t:.4g} s; Stefan's law: {stefan:.4g} s (the default mesh's <psi> is "
      f"{abs(t / stefan - 1):.1%} off R^2 / 8)")
