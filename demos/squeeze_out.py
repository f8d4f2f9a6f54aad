# # Squeeze-out of a smooth strip, and the paper's eq. (10)
#
# A rigid block pressed onto a fluid film squeezes it out through its drained edges. For a
# strip of width `w` drained on both long sides the averaged Reynolds equation (3) of the seed
# paper has a closed form, eq. (10): `1/u^2 = 1/u0^2 + 2 p0 t / (eta w^2)`. This demo builds
# such a strip as a scene, lets treadsim pick its effects, solves it and compares.
#
# Run it with `python demos/squeeze_out.py` (a few seconds).

# %%
import math

import treadsim
from treadsim.scene import scene_from_dict

# %% [markdown]
# A scene is a dict (or a TOML file) of SI numbers or strings with units. The strip is
# 10 mm wide along x, drained at x- and x+; its y sides are closed, so the flow is 1D.

# %%
scene = scene_from_dict({
    "geometry": {"kind": "rectangle", "length": "10 mm", "width": "10 mm",
                 "drained_sides": ["x-", "x+"]},
    "fluid": {"viscosity": "1 Pa*s"},
    "load": {"nominal_pressure": "0.1 MPa", "initial_separation": "50 um"},
    "time": {"end": "1000 s", "milestones": ["5 um", "2 um"]},
    "effects": {"block": "rigid"},
})

# %% [markdown]
# `treadsim.run` resolves the effects (a smooth rigid block: no contact law, no flow factor,
# the reduced method: one Poisson solve and an ODE in u) and returns the time series.

# %%
result = treadsim.run(scene)
for name, effect in result.summary["effects"].items():
    print(f"{name:12} {effect['choice']}")

w, p0, eta, u0 = 10e-3, 1e5, 1.0, 50e-6
for target, t in result.summary["milestones"]["separation"].items():
    closed = eta * w**2 / (2 * p0) * (1 / float(target) ** 2 - 1 / u0**2)
    print(f"u = {target} m at t = {t:.5g} s; eq. (10): {closed:.5g} s; "
          f"relative difference {abs(t / closed - 1):.2e}")
