"""Checkpoints of a time-stepped run, and ``treadsim run --resume DIR`` from the last one.

A checkpoint is the whole state of the time loop between two steps: the loop's (log time,
step size, the BDF history, the targets left, the counters), the block model's (every
attribute that is a dolfinx Function or Constant, or plain data: numbers, text, numpy arrays,
and lists, tuples and ``History`` of them) and the writer's (the rows so far, the centre-line
profiles, how many snapshots). It is written by every rank into ``DIR/checkpoint/NNNNNN/``
(``rank-R.npz``: that rank's arrays and a JSON tree), made valid by rank 0's ``complete.json``
(the scene, the ranks, the PETSc options) once every rank's file is in; the one before it is
kept, the older ones removed, so a kill at any moment leaves the last complete one, and a
resume falls back to the one before when the last does not read back (one warning line). The
snapshots' fields are kept once each, in ``DIR/checkpoint/snapshots/``, so that a resumed run
writes its snapshot file whole again. ``rank-R.npz`` holds local arrays: it fits only the same number of ranks
and the same mesh partition, which ``layout`` checks (the mesh's coordinates and each
space's dof ownership).

Written at each output time (``time.outputs``), every ``INTERVAL_S`` of wall time, and when
the run is stopped by SIGINT/SIGTERM (before it exits 130/143). Removed when the run ends
with its summary. The reduced method keeps none (it writes its rows at the end).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import time
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from .errors import UserError

FOLDER = "checkpoint"
COMPLETE = "complete.json"
INTERVAL_S = 600.0
"""Wall time between two checkpoints when no output time comes, s."""
UNREADABLE = (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile)
"""What reading a damaged checkpoint raises (truncated, emptied, replaced files)."""


# --- plain data <-> a JSON tree and arrays ------------------------------------------------------

class _NotPlain(Exception):
    pass


def _encode(value, arrays: dict, key: str):
    from .fem import dolfinx
    from .solvers.stepping import History

    if isinstance(value, dolfinx.fem.Function):
        arrays[key] = value.x.array.copy()
        return {"function": key}
    if isinstance(value, dolfinx.fem.Constant):
        arrays[key] = np.array(value.value)
        return {"constant": key}
    if isinstance(value, np.ndarray):
        arrays[key] = value
        return {"array": key}
    if isinstance(value, np.generic):
        return {"value": value.item()}
    if value is None or isinstance(value, (bool, int, float, str)):
        return {"value": value}
    if isinstance(value, History):
        return {"history": [_encode(value.tau, arrays, key + ".tau"),
                            _encode(value.u, arrays, key + ".u")]}
    if isinstance(value, (list, tuple)):
        kind = "list" if isinstance(value, list) else "tuple"
        return {kind: [_encode(v, arrays, f"{key}.{i}") for i, v in enumerate(value)]}
    raise _NotPlain(key)


def _decode(node: dict, arrays, current=None):
    """The value of ``node``; Functions and Constants are set in place in ``current``."""
    from .solvers.stepping import History

    (kind, item), = node.items()
    if kind == "function":
        current.x.array[:] = arrays[item]
        return current
    if kind == "constant":
        current.value = arrays[item]
        return current
    if kind == "array":
        return np.array(arrays[item])
    if kind == "value":
        return item
    if kind == "history":
        return History(_decode(item[0], arrays), _decode(item[1], arrays))
    olds = current if isinstance(current, (list, tuple)) and len(current) == len(item) \
        else [None] * len(item)
    values = [_decode(n, arrays, old) for n, old in zip(item, olds)]
    return values if kind == "list" else tuple(values)


def block_state(block, arrays: dict, prefix: str = "block.") -> dict:
    """Every plain attribute of a block model (see the module docstring), and those of its
    parts (an attribute whose class says ``PART``, e.g. ``solvers.cavitation.Cavitation``),
    as a JSON tree."""
    tree = {}
    for name, value in sorted(vars(block).items()):
        if getattr(type(value), "PART", False):
            tree[name] = {"part": block_state(value, arrays, f"{prefix}{name}.")}
            continue
        try:
            tree[name] = _encode(value, arrays, prefix + name)
        except _NotPlain:
            continue
    return tree


def restore_block(block, tree: dict, arrays) -> None:
    """Set the attributes of ``block_state`` back (a part's into the part the new block model
    has); a Function or Constant the new block model does not have yet is a scratch it makes
    when it needs one (e.g. ``_tmp``), and is left."""
    for name, node in tree.items():
        current = getattr(block, name, None)
        if "part" in node:
            restore_block(current, node["part"], arrays)
            continue
        if current is None and next(iter(node)) in ("function", "constant"):
            continue
        setattr(block, name, _decode(node, arrays, current))


def layout(block) -> str:
    """A digest of this rank's share of the mesh and of the dof layout of each function
    space of the block model: equal exactly when a checkpoint's arrays fit."""
    from .fem import dolfinx

    digest = hashlib.sha256()
    spaces = {}
    parts = [v for v in vars(block).values() if getattr(type(v), "PART", False)]
    for value in [*vars(block).values(), *(w for p in parts for w in vars(p).values())]:
        if isinstance(value, dolfinx.fem.Function):
            spaces.setdefault(id(value.function_space), value.function_space)
    for V in spaces.values():
        im = V.dofmap.index_map
        digest.update(np.asarray([*im.local_range, im.size_global, V.dofmap.index_map_bs])
                      .tobytes())
        digest.update(np.asarray(im.ghosts, dtype=np.int64).tobytes())
    mesh = block.pad.mesh
    digest.update(np.ascontiguousarray(mesh.geometry.x).tobytes())
    return digest.hexdigest()


# --- writing ------------------------------------------------------------------------------------

class Checkpointer:
    """Writes the checkpoints of one run into ``outdir/checkpoint`` (collective).

    Args:
        outdir: the run's folder.  comm: its communicator.
        block: the block model.  output: the ``RunOutput``.
        run: what a resume needs besides the state (JSON data): ``scene_file``,
            ``overrides``, ``scene`` and ``petsc_args`` (``treadsim.run.run_scene``).
        previous: the resumed checkpoint's ``complete.json`` (wall times, resumes), or None.
    """

    def __init__(self, outdir: Path, comm, block, output, run: dict, previous: dict | None):
        self.root = Path(outdir) / FOLDER
        self.comm, self.block, self.output = comm, block, output
        self.run = run
        numbers = [int(p.name) for p in self.root.glob("[0-9]*")] if comm.rank == 0 else None
        numbers = comm.bcast(numbers, root=0) if comm.size > 1 else numbers
        self.number = max([previous["number"] if previous else 0, *numbers])
        # the last two complete checkpoints (a damaged newer one than the resumed is not)
        self.kept = [self.root / f"{previous['number']:06d}"] if previous else []
        self.wall_before = previous["wall_s"] if previous else 0.0
        self.resumed = [*previous["resumed_at_s"], previous["time_s"]] if previous else []
        self.started = self.last = time.perf_counter()
        if comm.rank == 0:
            (self.root / "snapshots").mkdir(parents=True, exist_ok=True)
        comm.barrier()
        self.layout = layout(block)

    def due(self) -> bool:
        """Whether ``INTERVAL_S`` has passed since the last checkpoint (rank 0's clock)."""
        late = time.perf_counter() - self.last > INTERVAL_S
        return self.comm.bcast(late, root=0) if self.comm.size > 1 else late

    def snapshot(self, index: int, t: float, arrays: dict) -> None:
        """Keep the fields of snapshot ``index`` at time ``t`` (s) (this rank's share)."""
        np.savez(self.root / "snapshots" / f"{index}-rank-{self.comm.rank}.npz",
                 __time__=np.array(t), **arrays)

    def __call__(self, loop, stats) -> None:
        """Write a checkpoint of the loop between two steps (``solvers.integrate.Loop``) and
        its ``Stats``; collective."""
        self.number += 1
        folder = self.root / f"{self.number:06d}"
        if self.comm.rank == 0:
            folder.mkdir(parents=True, exist_ok=True)
        self.comm.barrier()
        arrays = {}
        tree = {"layout": self.layout,
                "loop": {f.name: _encode(getattr(loop, f.name), arrays, "loop." + f.name)
                         for f in fields(loop)},
                "stats": {f.name: _encode(getattr(stats, f.name), arrays, "stats." + f.name)
                          for f in fields(stats)},
                "block": block_state(self.block, arrays),
                "output": self.output.checkpoint_state(arrays)}
        _save(folder / f"rank-{self.comm.rank}.npz", tree, arrays)
        self.comm.barrier()
        if self.comm.rank == 0:
            info = {"number": self.number, "ranks": self.comm.size,
                    "time_s": float(np.exp(loop.tau)), "wall_s": self.wall(),
                    "resumed_at_s": self.resumed} | self.run
            tmp = folder / f".{COMPLETE}.tmp"
            tmp.write_text(json.dumps(info, indent=1, default=str))
            os.replace(tmp, folder / COMPLETE)
            self.kept = [*self.kept[-1:], folder]
            for old in self.root.glob("[0-9]*"):
                if old not in self.kept:
                    shutil.rmtree(old, ignore_errors=True)
        self.last = time.perf_counter()

    def wall(self) -> float:
        """Wall time of the run over all its attempts so far, s."""
        return self.wall_before + time.perf_counter() - self.started

    def remove(self) -> None:
        """The run ended with its summary: no checkpoint is needed any more (rank 0)."""
        if self.comm.rank == 0:
            shutil.rmtree(self.root, ignore_errors=True)


def _save(path: Path, tree: dict, arrays: dict) -> None:
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, __tree__=np.array(json.dumps(tree, default=float)), **arrays)
    os.replace(tmp, path)


# --- reading ------------------------------------------------------------------------------------

def complete(outdir: Path) -> list[Path]:
    """The complete checkpoints of a run folder, the last first.

    Raises:
        UserError: no folder, a finished run, or no complete checkpoint in it.
    """
    outdir = Path(outdir)
    if not outdir.is_dir():
        raise UserError(f"--resume {outdir}: no such folder")
    found = sorted((p for p in (outdir / FOLDER).glob("[0-9]*") if (p / COMPLETE).is_file()),
                   reverse=True)
    if not found:
        what = "a finished run (summary.json)" if (outdir / "summary.json").is_file() else \
            "no checkpoint (a run writes one at each time.outputs time, every " \
            f"{INTERVAL_S:g} s and when stopped; the reduced method writes none)"
        raise UserError(f"--resume {outdir}: holds {what}: nothing to resume")
    return found


@dataclass
class Resume:
    """A checkpoint read back on one rank: its folder, complete.json, JSON tree, arrays and
    kept snapshots ((time s, this rank's field arrays), in order)."""

    folder: Path
    info: dict
    tree: dict
    arrays: dict
    snapshots: list

    @classmethod
    def read(cls, outdir: Path, comm) -> "Resume":
        """This rank's part of the last complete checkpoint of ``outdir`` that every rank
        reads back whole; falling back to the one before is one warning line (rank 0).

        Raises:
            UserError: none to resume, none that reads back, or written by another number of
                ranks.
        """
        damaged = []
        for folder in complete(outdir):
            try:
                info = json.loads((folder / COMPLETE).read_text())
                ranks = info["ranks"]
            except UNREADABLE as e:
                info, ranks, why = None, comm.size, f"{COMPLETE}: {type(e).__name__}: {e}"
            if ranks != comm.size:
                raise UserError(f"--resume {outdir}: the checkpoint was written by "
                                f"{ranks} rank(s): resume it with mpiexec -n {ranks} (this is "
                                f"{comm.size})")
            if info is not None:
                state, why = _read_rank(folder, info, comm.rank)
            whys = comm.allgather(why) if comm.size > 1 else [why]
            why = next((w for w in whys if w is not None), None)
            if why is None:
                if damaged and comm.rank == 0:
                    logging.getLogger("treadsim").warning(
                        f"--resume {outdir}: checkpoint {damaged[0]}: resuming from the one "
                        f"before ({folder.name}, t = {info['time_s']:.6g} s)")
                return state
            damaged.append(f"{folder.name} {why}")
        raise UserError(f"--resume {outdir}: no checkpoint reads back: "
                        + "; ".join(damaged))

    def restore(self, block, stats):
        """Set the block model's state and the counters; returns the ``solvers.integrate.Loop``
        to go on with.

        Raises:
            UserError: the mesh or its partition differ from the checkpoint's (collective).
        """
        comm = block.comm
        fits = comm.allreduce(int(layout(block) == self.tree["layout"]), op=_min())
        if not fits:
            raise UserError(f"--resume {self.folder.parent.parent}: the mesh or its partition "
                            "over the ranks differ from the checkpoint's (another mesh, or "
                            "another MPI or partitioner): it cannot be resumed here")
        restore_block(block, self.tree["block"], self.arrays)
        for name, node in self.tree["stats"].items():
            setattr(stats, name, _decode(node, self.arrays))
        from .solvers.integrate import Loop

        loop = {name: _decode(node, self.arrays) for name, node in self.tree["loop"].items()}
        return Loop(**loop)


def _read_rank(folder: Path, info: dict, rank: int) -> tuple[Resume | None, str | None]:
    """``(this rank's part of the checkpoint in folder, None)``, or ``(None, why)`` when it
    does not read back whole (its arrays, its tree, the snapshots it names)."""
    try:
        with np.load(folder / f"rank-{rank}.npz", allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        tree = json.loads(str(arrays["__tree__"]))
        missing = [k for k in ("layout", "loop", "stats", "block", "output") if k not in tree]
        missing += [k for k in _array_keys(tree) if k not in arrays]
        if missing:
            raise KeyError(missing[0])
        snapshots = []
        for index in range(tree["output"]["snapshots"]):
            name = f"{index}-rank-{rank}.npz"
            with np.load(folder.parent / "snapshots" / name, allow_pickle=False) as data:
                snapshots.append((float(data["__time__"]),
                                  {k: data[k] for k in data.files if k != "__time__"}))
    except UNREADABLE as e:
        return None, f"rank {rank}: {type(e).__name__}: {e}"
    return Resume(folder, info, tree, arrays, snapshots), None


def _array_keys(node):
    """The array keys a checkpoint's JSON tree refers to."""
    if isinstance(node, dict):
        if len(node) == 1 and next(iter(node)) in ("function", "constant", "array"):
            yield next(iter(node.values()))
        else:
            for value in node.values():
                yield from _array_keys(value)
    elif isinstance(node, list):
        for value in node:
            yield from _array_keys(value)


def same_scene(scene, stored: dict) -> bool:
    """Whether ``scene`` is the one a checkpoint stored (``to_dict`` as JSON data)."""
    return json.loads(json.dumps(scene.to_dict(), default=str)) == stored


def _min():
    from .fem import MPI

    return MPI.MIN
