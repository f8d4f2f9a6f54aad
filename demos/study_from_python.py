# # A study from Python
#
# A study sweeps scene fields and collects metrics per case, as `treadsim study` does from
# the command line. From Python, `treadsim.load_study(path, overrides)` reads and checks it
# and `treadsim.study(spec, outdir)` runs it and returns the rows of its results.csv.
#
# Run it with `python demos/study_from_python.py` (about half a minute).

# %%
import tempfile
from pathlib import Path

import treadsim

# %% [markdown]
# A viscosity sweep of the smooth strip of `squeeze_out.py`, written as a study file. The
# override changes the base scene's load before the sweep applies.

# %%
folder = Path(tempfile.mkdtemp())
(folder / "strip.toml").write_text("""
metrics = ["time_to_separation 2 um"]
[base.geometry]
kind = "rectangle"
length = "10 mm"
width = "10 mm"
drained_sides = ["x-", "x+"]
[base.effects]
block = "rigid"
[base.load]
initial_separation = "50 um"
[base.time]
end = "1e3 s"
[[sweep]]
key = "fluid.viscosity"
values = [0.01, 0.1, 1.0]
""")
spec = treadsim.load_study(folder / "strip.toml", ["load.nominal_pressure=1e5"])
rows = treadsim.study(spec, folder / "out")

# %% [markdown]
# The time to reach 2 um scales with the viscosity (eq. (10) is linear in eta).

# %%
for row in rows:
    eta, t = row["fluid.viscosity [Pa s]"], row["time_to_separation_2um_s"]
    closed = eta * 0.01**2 / (2 * 1e5) * (1 / 2e-6**2 - 1 / 50e-6**2)
    print(f"eta = {eta:g} Pa s: {t:.4g} s (eq. (10): {closed:.4g} s)")
