"""treadsim: squeeze-out of fluid from soft contacts with hierarchical drainage channels.

Subpackages: ``treadsim.physics`` (closures, drainage, film terms), ``treadsim.geometry`` (gmsh pads, the
kinds registry), ``treadsim.solvers`` (dolfinx/PETSc), ``treadsim.outputs`` (records, reports).
Modules here: ``scene`` (scene files), ``units``, ``errors``, ``effects`` (the rules),
``problem`` (the resolve step) and the commands. The layers: docs/design.md s. 5.
From Python: ``treadsim.run(treadsim.load_scene("scene.toml"), outdir=None)`` returns a
``RunResult`` (the time series as numpy arrays and the summary);
``treadsim.study(treadsim.load_study("study.toml", ["KEY=VALUE"]), "DIR")`` runs a study and
returns its results.csv rows as dicts. dolfinx is imported only when a solve first needs it.
"""

__version__ = "0.1.0"


def __getattr__(name: str):
    if name == "load_scene":
        from .scene import load_scene

        return load_scene
    import importlib

    if name == "load_study":  # the app's, through the package's facade
        return importlib.import_module(".study", __name__).load_study
    if name in ("run", "study"):
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'treadsim' has no attribute {name!r}")
