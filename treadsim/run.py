"""``treadsim run``: solve one scene's squeeze-out and write its output folder (DESIGN.md s. 6).

Writes ``timeseries.csv`` (a row per accepted step, flushed as it is accepted),
``summary.json``, pressure snapshots at ``time.outputs`` (VTX, or XDMF without ADIOS2) and the
PNG plots of ``u(t)`` and the contact on log time. The folder is made only after the scene
validated and the mesh was built. Rank 0 writes the tables; the snapshots are collective.
The physics is in ``treadsim.solvers``; this module only drives it and reports.
"""

from __future__ import annotations

import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from .fem import MPI, PETSc, dolfinx  # noqa: F401 - import order (treadsim.fem)
from .errors import UserError

COLUMNS = ("time_s", "separation_m", "contact_area_ratio", "contact_load_share",
           "fluid_pressure_pa", "contact_pressure_pa", "fluid_volume_m3", "drain_outflow_m3",
           "drain_outflow_rate_m3_s", "snes_iterations")
PROGRESS_AFTER_S = 3.0


def run_command(scene, outdir: Path, petsc_args: list[str]) -> dict:
    """Run ``scene`` and write its output into ``outdir``; returns the summary (every rank).

    Args:
        scene: a validated ``treadsim.scene.Scene``.
        outdir: output folder (created here, after the mesh is built).
        petsc_args: PETSc options from the command line, e.g. ``["-snes_monitor"]``.

    Raises:
        UserError: an effect this solver does not have, or a step that cannot be taken
            (``StepFailure``; everything up to it is written first).
    """
    from .closures import closures_for_scene
    from .geometry import build_pad
    from .solvers.integrate import StepFailure, Stats, integrate
    from .solvers.options import merged_options
    from .solvers.rigid import RigidFilm
    from .solvers.stepping import StepControl

    comm = MPI.COMM_WORLD
    wall0 = time.perf_counter()
    block = _block_effect(scene)
    closures = closures_for_scene(scene)
    pad = build_pad(scene.geometry, scene.numerics, comm)
    options = merged_options(scene.numerics.petsc_options, petsc_args)
    film = RigidFilm(pad, closures, scene.fluid.viscosity, scene.load.nominal_pressure,
                     scene.numerics.element_degree, options)
    if comm.rank == 0:
        outdir.mkdir(parents=True, exist_ok=True)
    comm.barrier()

    t0, t_end, u0 = scene.time.start, scene.time.end, scene.load.initial_separation
    if not t0 < t_end:
        from .errors import SceneError

        raise SceneError("time.start", t0, f"must be < time.end ({t_end:g} s)")
    rows: list[dict] = []
    table = _Table(outdir / "timeseries.csv", comm)
    snapshots = _Snapshots(outdir, film)
    progress = _Progress(comm, t0, t_end)
    p0 = scene.load.nominal_pressure

    def row(t, u, fluid_pressure, outflow, rate, its):
        pc = float(closures.contact_pressure(np.array([u]))[0])
        area = closures.contact_area_ratio(np.array([u]))
        r = {"time_s": t, "separation_m": u,
             "contact_area_ratio": float(area[0]) if area is not None else None,
             "contact_load_share": pc / p0, "fluid_pressure_pa": fluid_pressure,
             "contact_pressure_pa": pc, "fluid_volume_m3": film.fluid_volume(u),
             "drain_outflow_m3": outflow, "drain_outflow_rate_m3_s": rate,
             "snes_iterations": its}
        rows.append(r)
        table.write(r)

    pc0 = float(closures.contact_pressure(np.array([u0]))[0])
    row(t0, u0, p0 - pc0, 0.0, 0.0, 0)

    def on_step(level):
        row(level.t, level.u, film.mean_block_pressure(), level.outflow, level.outflow_rate,
            level.snes_iterations)
        if level.output:
            snapshots.write(level.t)
        progress.update(level.t, level.u)

    control = StepControl(tolerance=scene.numerics.time_tolerance)
    stats = Stats()
    wall_setup = time.perf_counter() - wall0
    status, failure = "completed", None
    try:
        integrate(film, u0, t0, t_end, scene.time.outputs, control, on_step, stats)
    except StepFailure as e:
        status, failure = "failed", e
    finally:
        progress.stop()
        snapshots.close()
        table.close()
    wall_solve = time.perf_counter() - wall0 - wall_setup
    summary = _summary(scene, closures, block, film, rows, stats, status, failure, comm,
                       {"setup": wall_setup, "solve": wall_solve,
                        "total": wall_setup + wall_solve})
    if comm.rank == 0:
        (outdir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        _plots(outdir, rows, closures.has_area)
    if failure is not None:
        raise failure
    return summary


def _block_effect(scene) -> dict:
    """The block closure: rigid, with the compliance number that would call for more."""
    s = scene
    deflection = s.load.nominal_pressure * s.rubber.thickness / s.rubber.youngs_modulus
    numbers = {"winkler_deflection_m": deflection,
               "initial_separation_m": s.load.initial_separation}
    if s.effects.block == "compliant":
        raise UserError("effects.block = 'compliant' is not available yet: only the rigid "
                        "block is implemented; set effects.block = 'rigid' or 'auto'")
    reason = ("set in the scene" if s.effects.block == "rigid" else
              "auto: the rigid block is the implemented closure (compliance p0 h0 / E "
              f"= {deflection:.3g} m is reported, not modelled)")
    return {"choice": "rigid", "reason": reason, "numbers": numbers}


def _effect(scene, name: str, choice: str, numbers: dict) -> dict:
    given = getattr(scene.effects, name)
    reason = "set in the scene" if given != "auto" else \
        f"auto: from surface.model = {scene.surface.model!r}"
    return {"choice": choice, "reason": reason, "numbers": numbers}


def _contact(row: dict, has_area: bool) -> float:
    """The run's contact measure: A/A0 when the surface gives one, else the load share."""
    return row["contact_area_ratio"] if has_area else row["contact_load_share"]


def crossing_time(times, values, level: float) -> float | None:
    """First time (s) where ``values`` reaches ``level``, interpolated linearly in log time.

    Args:
        times: increasing times, s.
        values: the quantity at those times (crossing in either direction).
        level: the value to reach.
    """
    for i in range(1, len(times)):
        a, b = values[i - 1], values[i]
        if (a - level) * (b - level) <= 0 and a != b:
            s = (level - a) / (b - a)
            return float(math.exp((1 - s) * math.log(times[i - 1]) + s * math.log(times[i])))
    return None


def milestones(rows: list[dict], separations: list[float], has_area: bool) -> dict:
    """Arrival times at the separations (m) and at 50 % / 90 % of the final contact."""
    t = [r["time_s"] for r in rows]
    logu = [math.log(r["separation_m"]) for r in rows]
    sep = {f"{s:g}": crossing_time(t, logu, math.log(s)) for s in separations}
    contact = [_contact(r, has_area) for r in rows]
    final = contact[-1]
    frac = {}
    for f in (0.5, 0.9):
        frac[str(f)] = crossing_time(t, [c / final for c in contact], f) if final > 0 else None
    return {"separation": sep, "contact_fraction_of_final": frac}


def _versions() -> dict:
    import petsc4py

    from . import __version__

    return {"treadsim": __version__, "python": sys.version.split()[0],
            "dolfinx": dolfinx.__version__, "petsc4py": petsc4py.__version__,
            "petsc": ".".join(map(str, PETSc.Sys.getVersion())), "numpy": np.__version__}


def _summary(scene, closures, block, film, rows, stats, status, failure, comm, wall) -> dict:
    described = closures.describe()
    last = rows[-1]
    return {
        "status": status,
        "failure": str(failure) if failure else None,
        "scene": scene.to_dict(),
        "effects": {
            "contact": _effect(scene, "contact", closures.contact_choice, described),
            "flow_factor": _effect(scene, "flow_factor", closures.flow_factor_choice,
                                   described),
            "block": block,
        },
        "contact_measure": "area_ratio" if closures.has_area else "load_share",
        "milestones": milestones(rows, scene.time.milestones, closures.has_area),
        "final": {"time_s": last["time_s"], "separation_m": last["separation_m"],
                  "contact_area_ratio": last["contact_area_ratio"],
                  "contact_load_share": last["contact_load_share"]},
        "dofs": film.dofs,
        "element_degree": scene.numerics.element_degree,
        "mpi_ranks": comm.size,
        "steps": stats.steps,
        "rejected_steps": {"error": stats.rejected_error, "solve": stats.rejected_solve,
                           "positivity": stats.rejected_positivity},
        "snes_iterations": stats.snes_iterations,
        "ksp_iterations": stats.ksp_iterations,
        "wall_time_s": wall,
        "versions": _versions(),
    }


class _Table:
    """timeseries.csv, one row per accepted step, flushed at once (rank 0)."""

    def __init__(self, path: Path, comm):
        self.file = open(path, "w", newline="") if comm.rank == 0 else None
        if self.file:
            self.writer = csv.DictWriter(self.file, COLUMNS)
            self.writer.writeheader()

    def write(self, row: dict) -> None:
        if self.file:
            self.writer.writerow({k: "" if v is None else repr(float(v))
                                  if isinstance(v, (float, np.floating)) else v
                                  for k, v in row.items()})
            self.file.flush()

    def close(self) -> None:
        if self.file:
            self.file.close()


class _Snapshots:
    """The pressure field (Pa) at output times: VTX when ADIOS2 is there, else XDMF (P1)."""

    def __init__(self, outdir: Path, film):
        self.film = film
        mesh = film.V.mesh
        if dolfinx.has_adios2:
            self.p = dolfinx.fem.Function(film.V, name="pressure")
            self.writer = dolfinx.io.VTXWriter(mesh.comm, outdir / "pressure.bp", [self.p],
                                               engine="BP4")
        else:
            V1 = dolfinx.fem.functionspace(mesh, ("Lagrange", 1))
            self.p = dolfinx.fem.Function(V1, name="pressure")
            self.writer = dolfinx.io.XDMFFile(mesh.comm, outdir / "pressure.xdmf", "w")
            self.writer.write_mesh(mesh)

    def write(self, t: float) -> None:
        self.p.interpolate(self.film.pressure_field())
        if dolfinx.has_adios2:
            self.writer.write(t)
        else:
            self.writer.write_function(self.p, t)

    def close(self) -> None:
        self.writer.close()


class _Progress:
    """A rich progress bar over log time on rank 0, shown once a run passes a few seconds."""

    def __init__(self, comm, t0: float, t_end: float):
        self.on = comm.rank == 0 and sys.stderr.isatty()
        self.start = time.perf_counter()
        self.span = (math.log(t0), math.log(t_end))
        self.bar = None

    def update(self, t: float, u: float) -> None:
        if not self.on or time.perf_counter() - self.start < PROGRESS_AFTER_S:
            return
        if self.bar is None:
            from rich.progress import Progress

            self.bar = Progress(transient=True)
            self.bar.start()
            self.task = self.bar.add_task("squeeze-out", total=1.0)
        lo, hi = self.span
        self.bar.update(self.task, completed=(math.log(t) - lo) / (hi - lo),
                        description=f"t = {t:.3g} s  u = {u:.3g} m")

    def stop(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _plots(outdir: Path, rows: list[dict], has_area: bool) -> None:
    """separation.png and contact.png on log time (nothing before a first step)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if len(rows) < 2:
        return
    t = [r["time_s"] for r in rows]
    fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
    ax.loglog(t, [r["separation_m"] for r in rows])
    ax.set(xlabel="time (s)", ylabel="separation u (m)")
    fig.savefig(outdir / "separation.png", dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5, 3.5), layout="constrained")
    ax.semilogx(t, [_contact(r, has_area) for r in rows])
    ax.set(xlabel="time (s)", ylabel="A/A0" if has_area else "contact load share A p_cont / F_N")
    fig.savefig(outdir / "contact.png", dpi=120)
    plt.close(fig)
