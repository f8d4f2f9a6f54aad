"""Study files and the study driver: sweeps of scene parameters run as one MPI batch.

A study file (TOML) names a base scene (``base = "scenes/block1.toml"``, an inline
``[base]`` table, or both: ``[base]`` with ``from = "scenes/block1.toml"`` and the tables to
change), ``[[sweep]]`` axes (``key`` = a dotted scene path or ``hierarchy.levels``,
``values`` = a list or ``{lin = [a, b, n]}`` / ``{log = [a, b, n]}``, optional ``labels`` to
name the values, e.g. whole ``surface`` tables), ``combine`` = grid | zip,
``ranks_per_case`` and ``metrics``. Output (docs/design.md s. 6): ``DIR/results.csv``, one row per
case; ``DIR/cases/<id>/`` with each run's output and its ``result.json`` (a case is finished
exactly when it holds a readable row, and a ``done`` case's ``summary.json`` and
``timeseries.csv`` read back). A case runs in a private ``cases/.<id>.partial-HOST-PID`` that
is renamed into place once its result.json is in, so a case folder is whole or absent.
A swept column is named by its key and SI unit, ``fluid.viscosity [Pa s]`` (no unit for a
number without one); a labelled sweep has the label in ``KEY`` and its value beside it in
``KEY [unit]`` (or ``KEY value``: JSON for a whole table). A SIGINT/SIGTERM leaves the
running case unfinished.

The whole study (``run_study`` without a selection) locks the folder (``outputs.folder``) and
rewrites results.csv after every case. ``--case`` / ``--shard I/N`` (``select_cases``) run a
part of it with no lock, so that separate processes (a Slurm array, GNU parallel) share one
folder; ``--merge`` (``merge_study``) then assembles results.csv and the report.

Under ``mpiexec -n N`` the ranks form N / ranks_per_case groups, and the cases go to the
groups by a static longest-first schedule on ``treadsim plan``'s cost estimate
(``schedule``): no counter, no file lock, no messages while cases run. This module plans and
dispatches; the physics is in ``treadsim.run``.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import logging
import math
import os
import shutil
import socket
import sys
import time
import types
from dataclasses import dataclass, field, fields
from pathlib import Path

from . import interrupt
from .errors import SceneError, UserError
from .outputs.records import read_timeseries
from .scene import (_SECTIONS, _public_fields, Scene, parse_override, read_toml,
                    scene_from_dict, set_by_path)
from .units import DIMENSIONS, to_si

STUDY_KEYS = {"base", "sweep", "combine", "ranks_per_case", "metrics", "title", "marks"}
MAX_CASES = 10_000
"""Most cases a study may expand to (and most values of one axis)."""
METRICS = {
    # name: (argument dimension or None, column suffix)
    "time_to_contact": ("dimensionless", "s"),
    "time_to_separation": ("length", "s"),
    "separation_at": ("time", "m"),
    "contact_area_at": ("time", ""),
    "contact_fraction_at": ("time", ""),
    "time_to_contact_area": ("dimensionless", "s"),
    "time_to_equilibrium_contact": ("dimensionless", "s"),
    "equilibrium_fraction_at": ("time", ""),
    "final_separation": (None, "m"),
    "final_contact": (None, ""),
    "break_loose_friction": (None, ""),
    "initial_friction_slope": (None, "per_m"),
    "steady_friction": (None, ""),
    "distance_to_steady_friction": (None, "m"),
}
SLIDING_METRICS = {
    # metric name: its key in summary.json's sliding section (outputs.run_output)
    "break_loose_friction": "break_loose_friction_coefficient",
    "initial_friction_slope": "initial_friction_slope_per_m",
    "distance_to_steady_friction": "distance_to_steady_friction_m",
}
DEFAULT_METRICS = ["time_to_contact 0.5", "time_to_contact 0.9", "final_separation",
                   "final_contact"]


@dataclass(frozen=True)
class Metric:
    """One quantity collected from every case, e.g. ``time_to_contact 0.9``."""

    name: str
    argument: float | None
    text: str

    @property
    def column(self) -> str:
        arg = "" if self.argument is None else "_" + self.text.split(None, 1)[1].replace(" ", "")
        suffix = METRICS[self.name][1]
        return f"{self.name}{arg}" + (f"_{suffix}" if suffix else "")

    @property
    def columns(self) -> list[str]:
        """Its results.csv columns: ``column``, and beside the distance to steady friction
        ``steady_reached`` (true/false; the distance is empty when it is false)."""
        return [self.column] + ["steady_reached"] * (self.name == "distance_to_steady_friction")


@dataclass(frozen=True)
class Labelled:
    """A swept value shown by a name (e.g. a whole ``surface`` table called ``"glass"``)."""

    label: str
    value: object


@dataclass
class Case:
    """One scene of the sweep: its swept values (labels for labelled sweeps), its id, its raw
    and its validated scene, and the SI values of its labelled sweeps."""

    values: dict
    raw: dict
    scene: Scene
    case_id: str
    labelled: dict = field(default_factory=dict)


@dataclass
class Study:
    path: Path
    title: str
    keys: list
    cases: list
    ranks_per_case: int
    metrics: list
    marks: dict
    units: dict = field(default_factory=dict)
    """Swept key -> its SI unit as text ("" for none)."""
    labelled_keys: list = field(default_factory=list)

    def column(self, key: str) -> str:
        """The results.csv column of a swept key: ``key [unit]``, the label's for a labelled
        sweep, plain ``key`` without a unit."""
        unit = self.units.get(key, "")
        return key if key in self.labelled_keys or not unit else f"{key} [{unit}]"

    def value_column(self, key: str) -> str:
        """The column that holds a labelled sweep's values."""
        unit = self.units.get(key, "")
        return f"{key} [{unit}]" if unit else f"{key} value"

    def columns(self) -> list[str]:
        """The swept columns of results.csv, in order."""
        out = []
        for k in self.keys:
            out.append(self.column(k))
            if k in self.labelled_keys:
                out.append(self.value_column(k))
        return out


def _parse_metric(text) -> Metric:
    if not isinstance(text, str) or not text.split():
        raise SceneError("metrics", text, "must be strings like 'time_to_contact 0.9'")
    name, _, arg = text.strip().partition(" ")
    if name not in METRICS:
        raise SceneError("metrics", text, "unknown metric; allowed: " + ", ".join(METRICS))
    dim = METRICS[name][0]
    if (dim is None) != (not arg.strip()):
        raise SceneError("metrics", text, f"{name} takes {'no argument' if dim is None else 'one ' + dim}")
    value = None
    if dim is not None:
        try:
            value = to_si(_number_or_text(arg.strip()), dim)
        except ValueError as e:
            raise SceneError("metrics", text, str(e)) from None
        if dim == "dimensionless" and not 0 < value <= 1:
            raise SceneError("metrics", text, "the contact fraction must be in (0, 1]")
    return Metric(name, value, text.strip())


def _number_or_text(s: str):
    try:
        return float(s)
    except ValueError:
        return s


def _axis_values(i, axis) -> list:
    where = f"sweep[{i}].values"
    v = axis.get("values")
    if isinstance(v, list):
        values = v
    elif isinstance(v, dict) and len(v) == 1 and next(iter(v)) in ("lin", "log"):
        kind, spec = next(iter(v.items()))
        if not (isinstance(spec, list) and len(spec) == 3 and isinstance(spec[2], int)
                and all(isinstance(x, (int, float)) for x in spec[:2])):
            raise SceneError(where, v, f"{kind} needs [first, last, count] (numbers, SI)")
        a, b, n = spec
        if kind == "log" and (a <= 0 or b <= 0):
            raise SceneError(where, v, "log ranges need positive ends")
        if not 1 <= n <= MAX_CASES:
            raise SceneError(where, v, f"count must be >= 1 and <= {MAX_CASES}")
        if kind == "lin":
            values = [a + (b - a) * k / max(n - 1, 1) for k in range(n)]
        else:
            values = [math.exp(math.log(a) + (math.log(b) - math.log(a)) * k / max(n - 1, 1))
                      for k in range(n)]
    else:
        raise SceneError(where, v, "must be a list or {lin = [a, b, n]} / {log = [a, b, n]}")
    if not values:
        raise SceneError(where, v, "empty sweep: give at least one value")
    if len(values) > MAX_CASES:
        raise SceneError(where, f"[{len(values)} values]", f"at most {MAX_CASES} values")
    return values


def _check_key_path(key: str, base: dict) -> None:
    """Raise when ``key`` names no field of the scene model (values are checked per case)."""
    if key == "hierarchy.levels":
        if not base.get("geometry", {}).get("levels"):
            raise SceneError("sweep.key", key, "the base scene's geometry has no levels")
        return
    cls, node = Scene, base
    parts = key.split(".")
    for depth, part in enumerate(parts):
        name, _, index = part.partition("[")
        fields = _public_fields(cls)
        if name not in fields:
            raise SceneError("sweep.key", key, f"unknown key path: {name!r} is not a field of "
                             f"{cls.__name__.lower()} ({', '.join(fields)})")
        kind = fields[name].metadata["kind"]
        node = node.get(name, {}) if isinstance(node, dict) else {}
        if kind.startswith("sections:"):
            count = len(node) if isinstance(node, list) else 0
            if not index or not index.rstrip("]").isdigit() or not 1 <= int(index[:-1]) <= count:
                raise SceneError("sweep.key", key, f"{name} needs an index 1..{count}, "
                                 f"e.g. {name}[1]")
            cls, node = _SECTIONS[kind[9:]], node[int(index[:-1]) - 1]
        elif kind.startswith("section:"):
            cls = _SECTIONS.get(kind[8:])
        elif depth != len(parts) - 1:
            raise SceneError("sweep.key", key, f"{name} is a value, not a table")


def key_unit(key: str) -> str:
    """The SI unit of a swept key as text (``"Pa s"``), "" for counts, numbers without a
    unit, choices and whole tables."""
    if key == "hierarchy.levels":
        return ""
    cls, kind = Scene, ""
    for part in key.split("."):
        name = part.partition("[")[0]
        declared = {f.name: f for f in fields(cls)} if cls else {}
        if name not in declared:
            return ""
        kind = declared[name].metadata.get("kind", "")
        if kind.startswith("sections:"):
            cls = _SECTIONS.get(kind[9:])
        elif kind.startswith("section:"):
            cls = _SECTIONS.get(kind[8:])
        else:
            cls = None
    unit = DIMENSIONS.get(kind.removeprefix("list:"), "")
    return unit.replace("**", "^").replace("*", " ")


def _apply(raw: dict, key: str, value) -> None:
    if key == "hierarchy.levels":
        levels = raw["geometry"]["levels"]
        if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= len(levels):
            raise SceneError("hierarchy.levels", value, f"must be an integer 0..{len(levels)}")
        for lv in levels[value:]:
            lv["treatment"] = "absent"
    else:
        set_by_path(raw, key, value)


def case_id(scene: Scene) -> str:
    """12 hex digits of the SHA-256 of the resolved scene."""
    text = json.dumps(scene.to_dict(), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def load_study(path: str | Path, overrides: list[str] | tuple = ()) -> Study:
    """Read and check a study file and expand its cases (nothing runs, nothing is written);
    ``overrides`` (``KEY=VALUE`` strings, as ``treadsim run --set``) change the base scene
    before the sweep applies."""
    path = Path(path)
    raw = read_toml(path, "study")
    for k in raw:
        if k not in STUDY_KEYS:
            raise SceneError(k, raw[k], "unknown study key; allowed: " + ", ".join(sorted(STUDY_KEYS)))
    base_spec = raw.get("base")
    if isinstance(base_spec, str):
        base_path = (path.parent / base_spec)
        base, base_dir = read_toml(base_path), base_path.parent
    elif isinstance(base_spec, dict) and isinstance(base_spec.get("from"), str):
        base_path = (path.parent / base_spec["from"])
        base = _merged(read_toml(base_path), {k: v for k, v in base_spec.items() if k != "from"})
        base_dir = base_path.parent
    elif isinstance(base_spec, dict) and "from" not in base_spec:
        base, base_dir = base_spec, path.parent
    else:
        raise SceneError("base", base_spec, "must be a scene file name or an inline [base] table "
                         "(with from = a scene file name to start from)")
    base = json.loads(json.dumps(base))
    for text in overrides:
        set_by_path(base, *parse_override(text))
    scene_from_dict(json.loads(json.dumps(base)), base_dir)  # the base itself must be valid
    axes = raw.get("sweep", [])
    if not isinstance(axes, list) or not axes:
        raise SceneError("sweep", axes, "empty sweep: give at least one [[sweep]] axis")
    keys, value_lists = [], []
    for i, axis in enumerate(axes, 1):
        if not isinstance(axis, dict) or set(axis) - {"key", "values", "labels"} \
                or "key" not in axis:
            raise SceneError(f"sweep[{i}]", axis, "must be a table with key, values and "
                             "optional labels")
        if not isinstance(axis["key"], str):
            raise SceneError(f"sweep[{i}].key", axis["key"], "must be a dotted scene path in "
                             "quotes, e.g. \"fluid.viscosity\", or \"hierarchy.levels\"")
        _check_key_path(axis["key"], base)
        keys.append(axis["key"])
        values = _axis_values(i, axis)
        labels = axis.get("labels")
        if labels is not None:
            if not isinstance(labels, list) or len(labels) != len(values) or \
                    len(set(map(str, labels))) != len(labels):
                raise SceneError(f"sweep[{i}].labels", labels,
                                 f"must be {len(values)} distinct names, one per value")
            values = [Labelled(str(lb), v) for lb, v in zip(labels, values)]
        value_lists.append(values)
    if len(set(keys)) != len(keys):
        raise SceneError("sweep.key", keys, "each key may be swept once")
    combine = raw.get("combine", "grid")
    if combine == "grid" and math.prod(map(len, value_lists)) > MAX_CASES:
        raise SceneError("sweep", " x ".join(str(len(v)) for v in value_lists),
                         f"{math.prod(map(len, value_lists)):,} cases: at most {MAX_CASES:,}")
    if combine == "grid":
        combos = list(itertools.product(*value_lists))
    elif combine == "zip":
        if len({len(v) for v in value_lists}) != 1:
            raise SceneError("combine", combine, "zip needs axes of equal length "
                             f"({', '.join(str(len(v)) for v in value_lists)})")
        combos = list(zip(*value_lists))
    else:
        raise SceneError("combine", combine, "must be grid or zip")
    rpc = raw.get("ranks_per_case", 1)
    if isinstance(rpc, bool) or not isinstance(rpc, int) or rpc < 1:
        raise SceneError("ranks_per_case", rpc, "must be an integer >= 1")
    metrics = raw.get("metrics", DEFAULT_METRICS)
    if not isinstance(metrics, list):
        raise SceneError("metrics", metrics, "must be a list of strings, e.g. "
                         "[\"time_to_contact 0.9\", \"final_contact\"]")
    metrics = [_parse_metric(m) for m in metrics]
    for k, m in enumerate(metrics):
        if m.column in [n.column for n in metrics[:k]]:
            raise SceneError("metrics", m.text, f"repeats a metric (column {m.column}): "
                             "name each once")
    cases = []
    for number, combo in enumerate(combos, 1):
        case_raw = json.loads(json.dumps(base))
        values = dict(zip(keys, combo))
        try:
            for k, v in values.items():
                _apply(case_raw, k, v.value if isinstance(v, Labelled) else v)
            scene = scene_from_dict(case_raw, base_dir)
        except UserError as e:  # every case is checked before any runs
            swept = ", ".join(f"{k} = {v.label if isinstance(v, Labelled) else v!r}"
                              for k, v in values.items())
            raise UserError(f"case {number} of {len(combos)} ({swept}): {e}") from None
        shown = {k: (v.label if isinstance(v, Labelled) else _resolved(scene, k, v))
                 for k, v in values.items()}
        labelled = {k: _as_cell(_resolved(scene, k, v.value)) for k, v in values.items()
                    if isinstance(v, Labelled)}
        cases.append(Case(shown, case_raw, scene, case_id(scene), labelled))
    ids = [c.case_id for c in cases]
    if len(set(ids)) != len(ids):
        raise SceneError("sweep", keys, "two cases resolve to the same scene (a value repeats)")
    marks = raw.get("marks", {})
    if not isinstance(marks, dict):
        raise SceneError("marks", marks, "must be a table of label = time")
    try:
        marks = {str(k): to_si(v, "time") for k, v in marks.items()}
    except ValueError as e:
        raise SceneError("marks", raw["marks"], str(e)) from None
    labelled_keys = [k for k, vs in zip(keys, value_lists) if isinstance(vs[0], Labelled)]
    return Study(path, raw.get("title", path.stem), keys, cases, rpc, metrics, marks,
                 {k: key_unit(k) for k in keys}, labelled_keys)


def _as_cell(value):
    """A swept value as a results.csv cell: numbers and text as they are, tables as JSON."""
    if isinstance(value, (dict, list)):
        return json.dumps(value, sort_keys=True, default=str)
    return value


def _merged(scene: dict, changes: dict) -> dict:
    """``scene`` with the tables of ``changes`` merged in key by key (other values replaced)."""
    out = dict(scene)
    for k, v in changes.items():
        out[k] = _merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _resolved(scene: Scene, key: str, value):
    """The SI value a swept key took in the validated scene."""
    if key == "hierarchy.levels":
        return value
    node = scene
    for part in key.split("."):
        name, _, index = part.partition("[")
        node = getattr(node, name)
        if index:
            node = node[int(index[:-1]) - 1]
    return node if isinstance(node, (int, float, str)) else value


# --- metrics of a finished case ----------------------------------------------------------------

def _neighbours(times, t):
    """Indices of the samples on either side of time t (s) in increasing ``times``."""
    import numpy as np

    i = int(np.searchsorted(times, t))
    return [max(i - 1, 0), min(i, len(times) - 1)]


def _interp_log_time(times, values, t, log_values=False):
    """Value at time t by linear interpolation in log t, and in log value when
    ``log_values`` (power laws such as u(t)) and both neighbours are positive; None outside
    the run."""
    import numpy as np

    times, values = np.asarray(times, float), np.asarray(values, float)
    if len(times) == 0 or t < times[0] or t > times[-1]:
        return None
    if log_values and np.all(values[_neighbours(times, t)] > 0):
        return float(np.exp(np.interp(math.log(t), np.log(times), np.log(values))))
    return float(np.interp(math.log(t), np.log(times), values))


def collect_metrics(metrics: list, summary: dict, series: dict) -> dict:
    """Metric column -> value from a case's ``summary.json`` and ``timeseries.csv`` columns."""
    from .outputs.run_output import crossing_time, separation_crossing_time

    out = {}
    eq = (summary.get("equilibrium") or {}).get(
        "contact_area_ratio" if summary.get("contact_measure") == "area_ratio"
        else "contact_load_share")
    of_equilibrium = [c / eq if eq else math.nan for c in series["contact"]]
    for m in metrics:
        if m.name == "time_to_contact":
            v = crossing_time(series["time_s"], series["contact_fraction"], m.argument)
        elif m.name == "time_to_contact_area":
            v = crossing_time(series["time_s"], series["contact"], m.argument)
        elif m.name == "time_to_equilibrium_contact":
            v = crossing_time(series["time_s"], of_equilibrium, m.argument) if eq else None
        elif m.name == "equilibrium_fraction_at":
            v = _interp_log_time(series["time_s"], of_equilibrium, m.argument) if eq else None
        elif m.name == "time_to_separation":
            v = separation_crossing_time(series["time_s"], series["separation_m"], m.argument)
        elif m.name == "separation_at":
            v = _interp_log_time(series["time_s"], series["separation_m"], m.argument, True)
        elif m.name == "contact_area_at":
            v = _interp_log_time(series["time_s"], series["contact_area_ratio"], m.argument)
        elif m.name == "contact_fraction_at":
            v = _interp_log_time(series["time_s"], series["contact_fraction"], m.argument)
        elif m.name == "final_separation":
            v = summary.get("final", {}).get("separation_m")
        elif m.name == "steady_friction":
            v = (summary.get("sliding") or {}).get("steady", {}).get("friction_coefficient")
        elif m.name in SLIDING_METRICS:
            v = (summary.get("sliding") or {}).get(SLIDING_METRICS[m.name])
            if m.name == "distance_to_steady_friction":
                out["steady_reached"] = (summary.get("sliding") or {}).get("steady_reached")
        else:
            v = summary.get("final", {}).get("contact_area_ratio")
        out[m.column] = v
    return out


# --- results.csv ------------------------------------------------------------------------------

def _write_results(study: Study, outdir: Path) -> list[tuple[Case, str]]:
    """Rewrite results.csv from every finished case's result.json, atomically (a private
    temporary file renamed over it); returns the cases it lacks, with why (``damage``).

    Any process may do this at any time: a rewrite that raced with a case finishing
    elsewhere may miss that case, and the next rewrite (``--merge``, the study's end) has it."""
    columns = ["case_id", *study.columns(), *[c for m in study.metrics for c in m.columns],
               "status", "reason", "wall_time_s"]
    rows, missing = [], []
    for case in study.cases:
        why = damage(outdir, case)
        if why is not None:
            missing.append((case, why))
            continue
        row = json.loads((outdir / "cases" / case.case_id / "result.json").read_text())
        row = _with_metrics(study, case, outdir, row)
        named = {study.column(k): case.values[k] for k in study.keys}
        named |= {study.value_column(k): v for k, v in case.labelled.items()}
        rows.append(row | named)
    tmp = outdir / f".results.csv.{_owner()}"
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: _cell(r.get(k)) for k in columns})
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, outdir / "results.csv")
    return missing


def _cell(value):
    """A results.csv cell: empty for None, ``true``/``false`` as in JSON."""
    if value is None:
        return ""
    return json.dumps(value) if isinstance(value, bool) else value


def _with_metrics(study: Study, case: Case, outdir: Path, row: dict) -> dict:
    """A finished case's row, with metrics the study names but the row lacks (the study file
    gained a metric since the case ran) computed from the case's stored output, no solve."""
    missing = [m for m in study.metrics if any(c not in row for c in m.columns)]
    folder = outdir / "cases" / case.case_id
    if missing and row.get("status") == "done":
        summary = json.loads((folder / "summary.json").read_text())
        series = read_timeseries(folder / "timeseries.csv", case.scene.load.nominal_pressure)
        row = row | collect_metrics(missing, summary, series)
    return row


def _owner() -> str:
    """``HOST-PID`` of this process: names its private files in a shared folder."""
    return f"{socket.gethostname()}-{os.getpid()}"


PARTIAL = ".partial-"
"""A case runs in ``cases/.<id>.partial-HOST-PID`` and is renamed to ``cases/<id>`` when its
result.json is in: a case folder is whole or absent, whoever else runs cases beside it."""


def _publish(work: Path, folder: Path) -> None:
    """Put a finished case's folder ``work`` in place as ``folder`` by renames; a previous
    (damaged) ``folder`` is moved aside and removed; when another process published the case
    meanwhile, its folder is kept and ``work`` removed."""
    old = folder.parent / f".{folder.name}.old-{_owner()}"
    try:
        os.rename(folder, old)
    except FileNotFoundError:
        old = None
    try:
        os.rename(work, folder)
    except OSError:  # another process's folder arrived in between: the same case, finished
        shutil.rmtree(work, ignore_errors=True)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _remove_stale(cases: Path) -> None:
    """Remove the partial and set-aside case folders of processes of this host that have
    ended (killed mid-case); those of live processes, or of other hosts, stay."""
    host = socket.gethostname()
    for p in cases.glob(".*-*"):
        owner = p.name.split(PARTIAL, 1)[-1] if PARTIAL in p.name else \
            p.name.split(".old-", 1)[-1] if ".old-" in p.name else ""
        where, _, pid = owner.rpartition("-")
        if where != host or not pid.isdigit():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(p, ignore_errors=True)
        except PermissionError:
            pass  # alive, another user's


def _finish_case(case: Case, work: Path, folder: Path, status: str, reason: str,
                 metrics: dict, wall: float) -> None:
    row = {"case_id": case.case_id, **case.values, **metrics, "status": status,
           "reason": reason, "wall_time_s": round(wall, 3)}
    work.mkdir(parents=True, exist_ok=True)
    tmp = work / ".result.json.tmp"
    tmp.write_text(json.dumps(row, indent=1, default=str))
    os.replace(tmp, work / "result.json")
    _publish(work, folder)


def damage(outdir: Path, case: Case) -> str | None:
    """Why the case is not finished: "unfinished" without result.json, else what is damaged
    (a result.json that does not read back as its row, or a done case whose summary.json or
    timeseries.csv does not); None for a finished case."""
    folder = outdir / "cases" / case.case_id
    path = folder / "result.json"
    if not path.is_file():
        return "unfinished"
    try:
        row = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        return f"result.json unreadable ({type(e).__name__})"
    if not isinstance(row, dict) or row.get("case_id") != case.case_id or \
            row.get("status") not in ("done", "failed"):
        return "result.json is not this case's row"
    if row["status"] == "done":
        try:
            summary = json.loads((folder / "summary.json").read_text())
            if not isinstance(summary, dict) or "final" not in summary:
                return "summary.json holds no summary"
            if case.scene is not None:
                series = read_timeseries(folder / "timeseries.csv",
                                         case.scene.load.nominal_pressure)
                if not series.get("time_s") or any(math.isnan(x) for x in series["time_s"]):
                    return "timeseries.csv holds no rows"
        except (OSError, ValueError, KeyError, TypeError) as e:
            return f"summary.json or timeseries.csv unreadable ({type(e).__name__})"
    return None


# --- which cases: --case, --shard ---------------------------------------------------------------

def parse_shard(text: str) -> tuple[int, int]:
    """``"I/N"`` -> (I, N) with 1 <= I <= N; SceneError otherwise."""
    i, slash, n = (text or "").partition("/")
    if not (slash and i.strip().isdigit() and n.strip().isdigit()
            and 1 <= int(i) <= int(n)):
        raise SceneError("--shard", text, "must be I/N with integers 1 <= I <= N, e.g. 1/4 "
                         "(the I-th of N shares of the cases)")
    return int(i), int(n)


def select_cases(study: Study, case_ids=(), shard: str | None = None) -> list[Case] | None:
    """The cases ``--case`` (ids; each may be a comma list) or ``--shard I/N`` (every N-th
    case of the study's order, from the I-th) name, in the study's order; None for the whole
    study. SceneError for an unknown id, or both options at once."""
    ids = [i.strip() for text in case_ids for i in text.split(",") if i.strip()]
    if case_ids and shard is not None:
        raise SceneError("--shard", shard, "give --case or --shard, not both")
    if shard is not None:
        i, n = parse_shard(shard)
        return study.cases[i - 1::n]
    if not case_ids:
        return None
    by_id = {c.case_id: c for c in study.cases}
    for cid in ids:
        if cid not in by_id:
            raise SceneError("--case", cid, f"not a case of {study.path} (its {len(by_id)} "
                             "ids: treadsim study STUDY --list)")
    if not ids:
        raise SceneError("--case", ",".join(case_ids), "give at least one case id")
    wanted = set(ids)
    return [c for c in study.cases if c.case_id in wanted]


# --- the schedule inside one MPI job ----------------------------------------------------------

def estimated_seconds(case: Case) -> float:
    """``treadsim plan``'s estimate of a case's run time, s (0 for a case that cannot run:
    it fails at once)."""
    return _planned(case)[1]


def _planned(case: Case) -> tuple[dict | None, float]:
    """(the case's resolved effects, ``estimated_seconds``); (None, 0) for a case that cannot
    run."""
    from .geometry import estimate_elements
    from .plan import estimate
    from .problem import resolve

    try:
        problem = resolve(case.scene)
        elements = estimate_elements(problem.scene.geometry, problem.scene.numerics)
        seconds = estimate(problem.scene, problem.effects, elements)["estimated_seconds"]
        return problem.effects, float(seconds)
    except UserError:
        return None, 0.0


def schedule(costs: list[float], groups: int) -> list[list[int]]:
    """Longest first (LPT): each case, in order of decreasing cost, to the group with the
    least cost so far (ties: the lower group, then the earlier case). Returns each group's
    case indices in the order it runs them. Deterministic: every rank computes the same."""
    loads, plan = [0.0] * groups, [[] for _ in range(groups)]
    for i in sorted(range(len(costs)), key=lambda i: (-costs[i], i)):
        g = min(range(groups), key=lambda g: (loads[g], g))
        plan[g].append(i)
        loads[g] += costs[i]
    return plan


# --- the driver -------------------------------------------------------------------------------

def _run_case(study: Study, case: Case, outdir: Path, comm, petsc_args,
              outputs: str = "full") -> None:
    """Run one case on ``comm`` into its private folder and publish it; a failure is
    recorded, not raised; an interrupted case leaves nothing."""
    from .run import run_scene

    t0 = time.perf_counter()
    folder = outdir / "cases" / case.case_id
    work = Path(comm.bcast(str(folder.parent / f".{case.case_id}{PARTIAL}{_owner()}")
                          if comm.rank == 0 else None, root=0))
    metrics = {c: None for m in study.metrics for c in m.columns}
    try:
        summary = run_scene(case.scene, work, comm, petsc_args, progress=False,
                            outputs=outputs).summary
        series = read_timeseries(work / "timeseries.csv", case.scene.load.nominal_pressure)
        metrics = collect_metrics(study.metrics, summary, series)
        status, reason = "done", ""
    except interrupt.Interrupted:
        if comm.rank == 0:
            shutil.rmtree(work, ignore_errors=True)
        raise  # the case stays unfinished: --resume redoes it
    except UserError as e:
        status, reason = "failed", str(e)
    except Exception as e:  # noqa: BLE001 - a crashed case is recorded, the study goes on
        status, reason = "failed", f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"
    if comm.rank == 0:
        _finish_case(case, work, folder, status, reason, metrics, time.perf_counter() - t0)


def run_study(study: Study, outdir: Path, resume: bool, petsc_args=(),
              selection: list[Case] | None = None, outputs: str = "full") -> None:
    """Run the unfinished cases of ``study`` (or of ``selection``, from ``select_cases``)
    into ``outdir`` over MPI.COMM_WORLD.

    The whole study locks the folder and rewrites results.csv and the report; a selection
    takes no lock (other processes may run other cases into the same folder at once) and
    leaves results.csv to ``merge_study``. ``outputs = "minimal"``: each case writes its
    time series and summary only (``treadsim.run.run_scene``).

    Raises:
        UserError: the folder is locked, holds another study, or holds this one without
            ``resume`` (``outputs.folder.study_folder``; a selection needs no ``resume``).
        treadsim.interrupt.Interrupted: SIGINT/SIGTERM; finished cases are kept.
    """
    from .fem import MPI
    from .outputs.folder import shared_study_folder, study_folder

    world = MPI.COMM_WORLD
    rpc = study.ranks_per_case
    if world.size % rpc:
        raise SceneError("ranks_per_case", rpc, f"must divide the number of ranks ({world.size})")
    if selection is None:
        with study_folder(outdir, world, resume, study.path):
            _run_cases(study, study.cases, outdir, world, petsc_args, True, outputs)
    else:
        with shared_study_folder(outdir, world, study.path):
            _run_cases(study, selection, outdir, world, petsc_args, False, outputs)


def _write_marker(study: Study, outdir: Path) -> None:
    """study.json (which study the folder holds, its cases), replaced atomically: shards
    started together write the same file."""
    tmp = outdir / f".study.json.{_owner()}"
    tmp.write_text(json.dumps(
        {"study": str(study.path), "study_file": str(Path(study.path).resolve()),
         "keys": study.keys, "units": study.units, "cases": [
            {"case_id": c.case_id, **c.values} for c in study.cases]}, indent=1, default=str))
    os.replace(tmp, outdir / "study.json")


def _run_cases(study: Study, cases: list[Case], outdir: Path, world, petsc_args,
               whole: bool, outputs: str = "full") -> None:
    """Run the unfinished ``cases``: rank 0 finds them, the ranks estimate their costs
    (``estimated_seconds``, shared out), every group takes its part of the longest-first
    ``schedule``. ``whole``: rewrite results.csv after each case and the report at the end."""
    log = logging.getLogger("treadsim")
    rpc = study.ranks_per_case
    todo = None
    if world.rank == 0:
        _write_marker(study, outdir)
        (outdir / "cases").mkdir(exist_ok=True)
        _remove_stale(outdir / "cases")
        todo = []
        for c in cases:
            why = damage(outdir, c)
            if why is not None:
                if why != "unfinished":
                    log.warning(f"case {c.case_id}: {why}: redoing it")
                todo.append(c)
    todo = world.bcast(todo, root=0)
    groups = world.size // rpc
    costs = [0.0] * len(todo)
    if groups > 1:
        mine = [estimated_seconds(c) for c in todo[world.rank::world.size]]
        for r, values in enumerate(world.allgather(mine)):
            costs[r::world.size] = values
    number = world.rank // rpc
    group = world.Split(number, world.rank)
    leader = group.rank == 0
    try:
        for index in schedule(costs, groups)[number]:
            interrupt.check(group)
            case = todo[index]
            _run_case(study, case, outdir, group, petsc_args, outputs)
            if leader:
                status = json.loads((outdir / "cases" / case.case_id / "result.json").read_text())
                log.info(f"[{index + 1}/{len(todo)}, group {number}] case "
                         f"{case.case_id} {status['status']} in {status['wall_time_s']:.1f} s: "
                         + ", ".join(f"{k}={v}" for k, v in case.values.items()))
                if whole:
                    _write_results(study, outdir)
        interrupt.check(group)
    finally:
        group.Free()
    world.Barrier()
    if world.rank != 0:
        return
    if whole:
        _write_results(study, outdir)
        from .outputs.report import study_report

        study_report(study, outdir)
        log.info(f"study results: {outdir / 'results.csv'}  report: {outdir / 'report.md'}")
    else:
        left = sum(damage(outdir, c) is not None for c in study.cases)
        log.info(f"{len(cases)} case(s) selected, {len(todo)} run; the study has "
                 f"{len(study.cases) - left} of {len(study.cases)} cases finished: "
                 f"treadsim study {study.path} -o {outdir} --merge assembles results.csv")


def merge_study(study: Study, outdir: Path) -> list[tuple[Case, str]]:
    """``--merge``: results.csv and the report from the cases finished in ``outdir`` (by
    any processes), nothing run; one warning line per missing case. Returns those.

    Raises:
        UserError: ``outdir`` holds no study, or another one.
    """
    from .outputs.folder import check_holds_study
    from .outputs.report import study_report

    log = logging.getLogger("treadsim")
    check_holds_study(outdir, study.path)
    missing = _write_results(study, outdir)
    study_report(study, outdir)
    for case, why in missing:
        log.warning(f"case {case.case_id} missing ({why}): "
                    + ", ".join(f"{k}={v}" for k, v in case.values.items()))
    log.info(f"study results: {outdir / 'results.csv'} ({len(study.cases) - len(missing)} of "
             f"{len(study.cases)} cases)  report: {outdir / 'report.md'}")
    return missing


def study(spec: Study, outdir: str | Path, resume: bool = False, petsc_args=(),
          outputs: str = "full") -> list[dict]:
    """Run ``spec`` (``treadsim.load_study``) into ``outdir`` from Python, as ``treadsim study``
    does (over MPI.COMM_WORLD; ``resume`` finishes a stopped one), and return results.csv's
    rows: one dict per finished case, column -> value (numbers as floats, ``true``/``false``
    as booleans, text as text, an empty cell as None)."""
    outdir = Path(outdir)
    run_study(spec, outdir, resume, list(petsc_args), outputs=outputs)
    cells = {"": None, "true": True, "false": False}
    with open(outdir / "results.csv", newline="") as fh:
        return [{k: cells[v] if v in cells else _number_or_text(v) for k, v in row.items()}
                for row in csv.DictReader(fh)]


def plan_study_command(study) -> dict:
    """Print each case of ``study`` (``treadsim.study.load_study``) with its swept values, its
    block and method and its estimated cost, and the total (serial, and under the study's
    longest-first schedule on 2 groups); return ``{case_id: seconds}``."""
    from .outputs.report import case_label
    from .problem import resolve

    print(f"study: {study.path} ({len(study.cases)} cases)")
    costs = {}
    for case in study.cases:
        effects, costs[case.case_id] = _planned(case)
        if effects is None:  # the case's own one-line error
            resolve(case.scene)
        seconds = costs[case.case_id]
        print(f"  {case.case_id}  {case_label(study, case)}: {effects['block']['choice']}, "
              f"{effects['method']['choice']}, ~{seconds:.3g} s")
    total = sum(costs.values())
    groups = schedule(list(costs.values()), 2)
    longest = max(sum(list(costs.values())[i] for i in g) for g in groups) if groups else 0.0
    print(f"cost: estimated {total:.3g} s in all (CPU s, a model: see treadsim/plan.py); "
          f"~{longest:.3g} s wall under mpiexec -n {2 * study.ranks_per_case} "
          f"({study.ranks_per_case} rank(s) a case)")
    return costs


class _CallableModule(types.ModuleType):
    """This module, callable as ``treadsim.study(spec, outdir)`` (``study`` above), as
    ``treadsim.run`` is."""

    def __call__(self, spec, outdir, **kwargs) -> list[dict]:
        return study(spec, outdir, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
