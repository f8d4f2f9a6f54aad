"""The output folder of one run: the time series, the snapshots, summary.json and the plots.

``RunOutput`` is the one writer of every method (rigid transient, reduced, compliant):

- ``timeseries.csv``: ``COLUMNS`` plus the block model's own columns, a row per accepted
  level, flushed as it comes (rank 0);
- the snapshots of the block model's fields at ``time.outputs``: ``<name>.bp`` with VTX when
  dolfinx has ADIOS2, else ``<name>.xdmf`` (P1; collective); a block model with a 3D body
  (``body_field_spaces``: the elastic block) also writes its fields into ``body.bp``;
- ``summary.json`` from ``summary`` (the one place that assembles it);
- ``separation.png`` and ``contact.png`` on log time, ``friction.png`` (the friction
  coefficient against the sliding distance) for a sliding block, and ``centre_line.png`` (the
  block model's ``profile``: the compliant layer's separation, a sliding block's pressure,
  along the centre line at several times) for a block model that has one; with
  ``line_samples`` (the elastic block) also ``centre_line.csv``, those columns along the
  centre line at the same times.

With ``outdir=None`` nothing is written and the rows are only kept in memory.
"""

from __future__ import annotations

import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from ..fem import MPI, PETSc, dolfinx  # noqa: F401 - import order (treadsim.fem)
from .plots import run_plots
from .provenance import provenance

BODY_SNAPSHOT = "body"
"""The file stem of the 3D body's snapshots (``body.bp``)."""
COLUMNS = ("time_s", "separation_m", "contact_area_ratio", "contact_load_share",
           "fluid_pressure_pa", "contact_pressure_pa", "fluid_volume_m3", "drain_outflow_m3",
           "drain_outflow_rate_m3_s", "snes_iterations")
PROGRESS_AFTER_S = 3.0
PROFILE_TIMES = 7
"""Times (log-spaced over the run, plus the output times) of the centre-line profiles."""

CONTACT_FRACTIONS = (0.5, 0.9)
"""The fractions of the final and of the equilibrium contact whose arrival times are kept."""


class RunOutput:
    """The writer of one run.

    Args:
        outdir: output folder (made here), or None to write nothing.
        comm: the run's communicator.
        block: the block model (``columns``, ``field_spaces``, optionally ``centre_line`` and
            ``sample`` for the centre-line profiles, ``line_samples`` for
            ``centre_line.csv``, ``body_field_spaces`` for ``body.bp``).
        nominal_pressure: p0, Pa (the load share is p_cont / p0).
        time_span: (t0, t_end), s.
        outputs: the scene's output times, s.
        progress: show a progress bar on rank 0 once a run passes a few seconds.
    """

    def __init__(self, outdir: Path | None, comm, block, nominal_pressure: float,
                 time_span: tuple[float, float], outputs, progress: bool,
                 minimal: bool = False):
        self.outdir, self.comm, self.p0 = outdir, comm, float(nominal_pressure)
        self.minimal = minimal
        """``--outputs minimal``: the table and the summary only."""
        self.rows: list[dict] = []
        self.columns = COLUMNS + tuple(block.columns)
        if outdir is not None:
            outdir = self.outdir = Path(outdir)
            if comm.rank == 0:
                outdir.mkdir(parents=True, exist_ok=True)
            comm.barrier()
        self.table = TimeseriesTable(outdir / "timeseries.csv" if outdir else None, comm,
                                     self.columns)
        drawn = outdir is not None and not minimal
        snapped = drawn and len(outputs) > 0  # no empty snapshot file without output times
        self.snapshots = Snapshots(outdir, block.snapshot_name, block.field_spaces()) \
            if snapped else None
        body = block.body_field_spaces()
        self.body_snapshots = Snapshots(outdir, BODY_SNAPSHOT, body) \
            if snapped and body else None
        t0, t_end = time_span
        self.profile_block = block if block.profile and drawn else None
        if self.profile_block:
            self.line = block.centre_line()
            self.profile_times = sorted(set(np.geomspace(t0, t_end, PROFILE_TIMES).tolist())
                                        | {t for t in outputs if t0 < t <= t_end})
            self.profiles: list = []
            self.line_samples = block.line_samples
            self.line_columns: list = []
        self.bar = Progress(comm, t0, t_end) if progress and comm.rank == 0 else None
        self.kept = 0
        """Snapshots written so far."""

    def add(self, level, quantities: dict) -> None:
        """Write the row of an accepted level: its time, outflow and iterations, and the
        block model's ``quantities`` (``row``)."""
        pc = quantities["contact_pressure_pa"]
        row = {"time_s": level.t, "separation_m": quantities["separation_m"],
               "contact_area_ratio": quantities["contact_area_ratio"],
               "contact_load_share": pc / self.p0,
               "fluid_pressure_pa": quantities["fluid_pressure_pa"],
               "contact_pressure_pa": pc, "fluid_volume_m3": quantities["fluid_volume_m3"],
               "drain_outflow_m3": level.outflow, "drain_outflow_rate_m3_s": level.outflow_rate,
               "snes_iterations": level.snes_iterations}
        row |= {k: quantities[k] for k in self.columns[len(COLUMNS):]}
        self.rows.append(row)
        self.table.write(row)
        if self.profile_block:
            while self.profile_times and level.t >= self.profile_times[0] * (1 - 1e-12):
                self.profile_times.pop(0)
                prof = self.profile_block.sample(self.line)
                columns = self.line_samples(self.line) if self.line_samples else None
                if self.comm.rank == 0:
                    self.profiles.append((level.t, prof))
                    if self.line_samples:
                        self.line_columns.append(columns)
        if self.bar:
            self.bar.update(level.t, row["separation_m"])

    def snapshot(self, t: float, fields: dict) -> None:
        """Write the fields (name -> dolfinx Function, SI) at time t (s); collective."""
        if self.snapshots:
            self.snapshots.write(t, fields)
            if self.body_snapshots:
                self.body_snapshots.write(t, fields)
            self.kept += 1

    def snapshot_arrays(self) -> dict:
        """The fields of the last snapshot (this rank's dofs), by name; the body's prefixed
        ``body.`` (what a checkpoint keeps)."""
        arrays = self.snapshots.arrays()
        if self.body_snapshots:
            arrays |= {f"body.{k}": v for k, v in self.body_snapshots.arrays().items()}
        return arrays

    def checkpoint_state(self, arrays: dict) -> dict:
        """What a resumed run needs of this writer (``treadsim/checkpoint.py``): the rows, the
        number of snapshots and the centre-line profiles (their arrays into ``arrays``)."""
        state = {"rows": self.rows, "snapshots": self.kept}
        if self.profile_block:
            for i, (_, values) in enumerate(self.profiles):
                arrays[f"profile.{i}"] = values
            for i, columns in enumerate(self.line_columns):
                for name, values in columns.items():
                    arrays[f"line.{i}.{name}"] = values
            state |= {"profile_times": self.profile_times,
                      "profiles": [t for t, _ in self.profiles]}
        return state

    def restore(self, state: dict, snapshots: list, arrays) -> None:
        """Go on from a checkpoint (``checkpoint_state``, with its ``arrays``): its rows
        written again, its snapshots (``(t, fields)`` of this rank) written again into a new
        snapshot file, its profiles kept."""
        for row in state["rows"]:
            self.rows.append(row)
            self.table.write(row)
        for t, fields in snapshots:
            self.snapshots.replay(t, {k: v for k, v in fields.items()
                                      if not k.startswith("body.")})
            if self.body_snapshots:
                self.body_snapshots.replay(t, {k[5:]: v for k, v in fields.items()
                                               if k.startswith("body.")})
            self.kept += 1
        if self.profile_block:
            self.profile_times = state["profile_times"]
            self.profiles = [(t, arrays[f"profile.{i}"]) for i, t in enumerate(state["profiles"])]
            if self.line_samples and self.comm.rank == 0:
                self.line_columns = [
                    {k.split(".", 2)[2]: arrays[k] for k in arrays
                     if k.startswith(f"line.{i}.")} for i in range(len(self.profiles))]

    def close(self) -> None:
        """Close the table and the snapshots (the rows stay)."""
        if self.bar:
            self.bar.stop()
        if self.snapshots:
            self.snapshots.close()
        if self.body_snapshots:
            self.body_snapshots.close()
        self.table.close()

    def finish(self, summary: dict, has_area: bool) -> None:
        """Write summary.json and the plots (rank 0)."""
        if self.outdir is None or self.comm.rank != 0:
            return
        (self.outdir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        if self.minimal:
            return
        run_plots(self.outdir, self.rows, has_area, summary.get("equilibrium"),
                  summary.get("sliding"))
        if self.profile_block:
            profile_plot(self.outdir / "centre_line.png", self.line[:, 0], self.profiles,
                         *self.profile_block.profile)
            if self.line_samples:
                write_line_columns(self.outdir / "centre_line.csv", self.line[:, 0],
                                   [t for t, _ in self.profiles], self.line_columns)

    def series(self) -> dict:
        """The time series as numpy arrays, one per column (NaN where a value is None)."""
        return {c: np.array([np.nan if r[c] is None else r[c] for r in self.rows], dtype=float)
                for c in self.columns}


def summary(scene, closures, effects: dict, rows: list[dict], stats, status: str, failure,
            comm, wall: dict, dofs: int, facts: dict, petsc_options: dict | None = None) -> dict:
    """summary.json: the run's status, scene, resolved effects, milestones, equilibrium,
    final state, counts, wall times (s) and versions, then the method's ``facts``
    (``{"reduced": {...}}``, ``{"compliant": {...}}`` or nothing). A NaN or inf in the rows
    makes a completed run ``failed``. ``petsc_options``: the solver's, for the provenance
    (``outputs.provenance``)."""
    last = rows[-1]
    bad = _nonfinite(rows)
    if bad and status == "completed":  # a NaN or inf is never a result
        status, failure = "failed", f"non-finite result: {bad}"
    eq = equilibrium(closures, scene.load.nominal_pressure)
    return {
        "status": status,
        "failure": str(failure) if failure else None,
        "scene": scene.to_dict(),
        "effects": effects,
        "contact_measure": "area_ratio" if closures.has_area else "load_share",
        "milestones": milestones(rows, scene.time.milestones, closures.has_area, eq),
        "equilibrium": eq,
        "final": {"time_s": last["time_s"], "separation_m": last["separation_m"],
                  "contact_area_ratio": last["contact_area_ratio"],
                  "contact_load_share": last["contact_load_share"]},
        "dofs": dofs,
        "element_degree": scene.numerics.element_degree,
        "mpi_ranks": comm.size,
        "steps": stats.steps,
        "rejected_steps": {"error": stats.rejected_error, "solve": stats.rejected_solve,
                           "positivity": stats.rejected_positivity},
        "snes_iterations": stats.snes_iterations,
        "ksp_iterations": stats.ksp_iterations,
        "wall_time_s": wall,
        "versions": versions(),
        "provenance": provenance(petsc_options),
    } | sliding_summary(scene, rows) | facts


STEADY_FRICTION_BAND = 0.05
"""``distance_to_steady_friction_m``: the friction stays within this fraction of its value at
``time.end`` after that distance."""
STEADY_SPAN_FRACTION = 0.25
"""``steady_reached``: the friction stayed within the band over at least this fraction of the
distance slid (the last quarter); a curve that enters it later is still approaching."""
INITIAL_SLOPE_DISTANCE = 5e-3
"""``initial_friction_slope_per_m``: the sliding distance (m) over which the initial slope of
the friction coefficient is taken (the paper's linear rise, section 4.1)."""


def friction_metrics(distance, friction) -> dict:
    """The friction of a sliding run against its sliding distance (docs/outputs.md):

    - ``break_loose_friction_coefficient``: mu at the first sample after the onset
      (sliding distance > 0; the runs sample the first micrometres of sliding);
    - ``initial_friction_slope_per_m``: the secant ``(mu(x5) - mu(x1)) / (x5 - x1)``, 1/m,
      from that first sample x1 to ``x5 = INITIAL_SLOPE_DISTANCE``, mu linear in x between
      samples (None when the run slides less);
    - ``friction_coefficient`` (the steady value): mu at the last sample (``time.end``);
    - ``distance_to_steady_friction_m``: the sliding distance of the first sample from which
      every later sample stays within ``STEADY_FRICTION_BAND`` of that last value (x1 for a
      run that is steady from its first sample); None without a friction coefficient, and
      when the steady friction was not reached;
    - ``steady_reached``: whether that stretch covers at least ``STEADY_SPAN_FRACTION`` of
      the distance slid (None without a friction coefficient).

    ``distance`` (m) and ``friction`` (mu, None where F_N <= 0) are the time series' columns,
    in time order. Samples before the onset (distance 0) are ignored."""
    sliding = [(x, mu) for x, mu in zip(distance, friction) if x > 0 and mu is not None
               and math.isfinite(mu)]
    out = {"break_loose_friction_coefficient": None, "initial_friction_slope_per_m": None,
           "friction_coefficient": None, "distance_to_steady_friction_m": None,
           "steady_reached": None}
    if not sliding:
        return out
    x = np.array([s[0] for s in sliding])
    mu = np.array([s[1] for s in sliding])
    final = float(mu[-1])
    outside = np.flatnonzero(np.abs(mu - final) > STEADY_FRICTION_BAND * abs(final))
    steady_from = float(x[0] if len(outside) == 0 else x[outside[-1] + 1])
    reached = bool(x[-1] - steady_from >= STEADY_SPAN_FRACTION * x[-1])
    out |= {"break_loose_friction_coefficient": float(mu[0]), "friction_coefficient": final,
            "distance_to_steady_friction_m": steady_from if reached else None,
            "steady_reached": reached}
    if x[-1] >= INITIAL_SLOPE_DISTANCE * (1 - 1e-9) and x[0] < INITIAL_SLOPE_DISTANCE:
        at_end = float(np.interp(INITIAL_SLOPE_DISTANCE, x, mu))
        out["initial_friction_slope_per_m"] = (at_end - mu[0]) / (INITIAL_SLOPE_DISTANCE - x[0])
    return out


def sliding_summary(scene, rows: list[dict]) -> dict:
    """summary.json's ``sliding`` section (empty for a standing block): speed, start, the
    break-loose friction, the initial slope, the steady friction coefficient and separation
    at ``time.end``, the distance to steady friction and whether it was reached
    (``friction_metrics``)."""
    if not rows or "friction_coefficient" not in rows[-1]:
        return {}
    last = rows[-1]
    m = friction_metrics([r["sliding_distance_m"] for r in rows],
                         [r["friction_coefficient"] for r in rows])
    return {"sliding": {"velocity_m_s": scene.sliding.velocity, "start_s": scene.sliding.start,
                        "break_loose_friction_coefficient":
                            m["break_loose_friction_coefficient"],
                        "initial_friction_slope_per_m": m["initial_friction_slope_per_m"],
                        "initial_slope_distance_m": INITIAL_SLOPE_DISTANCE,
                        "steady": {"friction_coefficient": m["friction_coefficient"],
                                   "separation_m": last["separation_m"]},
                        "distance_to_steady_friction_m": m["distance_to_steady_friction_m"],
                        "steady_reached": m["steady_reached"]}}


def _nonfinite(rows: list[dict]) -> str | None:
    """The first value of ``rows`` that is NaN or inf, as ``column = value at t = ... s``;
    None when every number is finite (None entries are columns a run does not have)."""
    for r in rows:
        for key, value in r.items():
            if isinstance(value, (float, np.floating)) and not math.isfinite(value):
                return f"{key} = {value} at t = {r['time_s']:g} s"
    return None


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


def separation_crossing_time(times, separations, level: float) -> float | None:
    """First time (s) where the separation (m) reaches ``level`` (m, > 0), interpolated in log
    time and log separation; linearly in the separation over a step that ends at or below
    zero (a free tilt can take the separation at the pivot below zero while every gap stays
    open, docs/sliding.md)."""
    for i in range(1, len(times)):
        a, b = separations[i - 1], separations[i]
        if (a - level) * (b - level) <= 0 and a != b:
            if a > 0 and b > 0:
                s = (math.log(level) - math.log(a)) / (math.log(b) - math.log(a))
            else:
                s = (level - a) / (b - a)
            return float(math.exp((1 - s) * math.log(times[i - 1]) + s * math.log(times[i])))
    return None


def equilibrium(closures, p0: float) -> dict | None:
    """The squeezed-out state, where the asperities (and a disjoining film) carry the whole
    load: separation (m) from ``p_cont(u) + Pi(u) = p0``, its A/A0 (None without an area)
    and the asperities' share of the load; None where no such state exists (no contact law
    and no repulsive film)."""
    from ..physics.closures import equilibrium_separation

    if not closures.has_normal_stress():
        return None
    u_eq = equilibrium_separation(closures.normal_stress, p0)
    if u_eq is None:
        return None
    area = closures.contact_area_ratio([u_eq])
    share = 1.0 if closures.interface is None else \
        float(closures.contact_pressure([u_eq])[0]) / p0
    state = {"separation_m": u_eq, "contact_area_ratio": None if area is None else float(area[0]),
             "contact_load_share": share}
    if closures.interface is not None:  # the rest of the load: the disjoining film's
        state["disjoining_load_share"] = 1.0 - share
    return state


def milestones(rows: list[dict], separations: list[float], has_area: bool,
               equilibrium_state: dict | None = None) -> dict:
    """Arrival times at the separations (m), at 50 % / 90 % of the final contact (the
    contact at ``time.end``) and, with a contact law, at 50 % / 90 % of the equilibrium
    contact (independent of ``time.end``)."""
    t = [r["time_s"] for r in rows]
    u = [r["separation_m"] for r in rows]
    sep = {f"{s:g}": separation_crossing_time(t, u, s) for s in separations}
    contact = [_contact(r, has_area) for r in rows]

    def fractions_of(reference):
        if not reference or reference <= 0:
            return {str(f): None for f in CONTACT_FRACTIONS}
        return {str(f): crossing_time(t, [c / reference for c in contact], f)
                for f in CONTACT_FRACTIONS}

    out = {"separation": sep, "contact_fraction_of_final": fractions_of(contact[-1])}
    key = "contact_area_ratio" if has_area else "contact_load_share"
    if equilibrium_state is not None and equilibrium_state[key]:  # some contact to reach
        out["contact_fraction_of_equilibrium"] = fractions_of(equilibrium_state[key])
    return out


def versions() -> dict:
    """Versions of treadsim and the stack under it (``outputs.provenance``)."""
    from .provenance import versions as stack

    return stack()


class TimeseriesTable:
    """timeseries.csv, one row per accepted step, flushed at once (rank 0; nothing when
    ``path`` is None)."""

    def __init__(self, path: Path | None, comm, columns=COLUMNS):
        self.file = open(path, "w", newline="") if path and comm.rank == 0 else None
        if self.file:
            self.writer = csv.DictWriter(self.file, columns)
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


class Snapshots:
    """Fields at output times: ``<name>.bp`` with VTX when ADIOS2 is there, else
    ``<name>.xdmf`` (each field interpolated into P1).

    Args:
        outdir: output folder.  name: the file's stem.
        spaces: field name -> its function space (all on one mesh).
    """

    def __init__(self, outdir: Path, name: str, spaces: dict):
        mesh = next(iter(spaces.values())).mesh
        if dolfinx.has_adios2:
            self.name = f"{name}.bp"
            self.targets = {k: dolfinx.fem.Function(V, name=k) for k, V in spaces.items()}
            self.writer = dolfinx.io.VTXWriter(mesh.comm, outdir / self.name,
                                               list(self.targets.values()), engine="BP4")
        else:
            self.name = f"{name}.xdmf"
            self.targets = {k: dolfinx.fem.Function(dolfinx.fem.functionspace(
                mesh, ("Lagrange", 1, V.value_shape)), name=k) for k, V in spaces.items()}
            self.writer = dolfinx.io.XDMFFile(mesh.comm, outdir / self.name, "w")
            self.writer.write_mesh(mesh)

    def write(self, t: float, fields: dict) -> None:
        """Write the fields (name -> Function) at time t (s)."""
        for k, f in self.targets.items():
            f.interpolate(fields[k])
        if dolfinx.has_adios2:
            self.writer.write(t)
        else:
            for f in self.targets.values():
                self.writer.write_function(f, t)

    def arrays(self) -> dict:
        """The fields of the last snapshot (this rank's dofs), by name."""
        return {k: f.x.array.copy() for k, f in self.targets.items()}

    def replay(self, t: float, arrays: dict) -> None:
        """Write again a snapshot kept by ``arrays`` (those of ``arrays()`` then)."""
        for k, f in self.targets.items():
            f.x.array[:] = arrays[k]
        if dolfinx.has_adios2:
            self.writer.write(t)
        else:
            for f in self.targets.values():
                self.writer.write_function(f, t)

    def close(self) -> None:
        self.writer.close()


class Progress:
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
            from rich.progress import Progress as Bar

            self.bar = Bar(transient=True)
            self.bar.start()
            self.task = self.bar.add_task("squeeze-out", total=1.0)
        lo, hi = self.span
        self.bar.update(self.task, completed=(math.log(t) - lo) / (hi - lo),
                        description=f"t = {t:.3g} s  u = {u:.3g} m")

    def stop(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def write_line_columns(path: Path, x: np.ndarray, times: list, columns: list[dict]) -> None:
    """centre_line.csv: ``time_s``, ``x_m`` (along the centre line) and the block model's
    ``line_samples`` columns (SI; empty off the film), one row per point and profile time."""
    names = list(columns[0]) if columns else []
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["time_s", "x_m", *names])
        for t, values in zip(times, columns):
            for i, xi in enumerate(x):
                out.writerow([repr(float(t)), repr(float(xi)),
                              *("" if not math.isfinite(values[n][i]) else repr(float(values[n][i]))
                                for n in names)])


def profile_plot(path: Path, x: np.ndarray, profiles: list, label: str = "separation u (m)",
                 log: bool = True) -> None:
    """centre_line.png: the block's profile quantity (``label``: u of the compliant layer,
    p of a sliding block) along the centre line (x in mm) at the profile times (a Figure)."""
    from matplotlib import colormaps

    from .plots import figure, legend_outside

    fig, ax = figure((7, 4))
    cmap = colormaps["viridis"]
    scale = 1.0
    if label.endswith("(Pa)"):  # pressures in kPa or MPa
        top = max((float(np.nanmax(np.abs(u))) for _, u in profiles if np.isfinite(u).any()),
                  default=0.0)
        scale, unit = (1e6, "MPa") if top >= 1e6 else (1e3, "kPa") if top >= 1e3 else (1.0, "Pa")
        label = label.replace("(Pa)", f"({unit})")
    for i, (t, u) in enumerate(profiles):
        (ax.semilogy if log else ax.plot)(x * 1e3, np.asarray(u) / scale,
                                          color=cmap(i / max(1, len(profiles) - 1)),
                                          label=f"t = {t:.3g} s")
    ax.set(xlabel="x along the centre line (mm)", ylabel=label,
           title=f"{label.split(' (')[0]} along the centre line")
    legend_outside(ax)
    fig.savefig(path, dpi=120)
