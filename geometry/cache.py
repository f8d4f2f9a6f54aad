"""The mesh cache: a meshed pad stored as a dolfinx mesh under a hash of everything that shapes it.

The key hashes the scene's ``[geometry]`` table (a level's ``homogenized`` and ``absent`` are the
same there: neither is meshed), the mesh settings (``numerics.mesh_size``,
``numerics.elements_across_channel``), gmsh's version and the source of this package (so any
change to the meshing code is a new key). Fluids, loads, roughness, time and solver settings
are not in it: a sweep over them meshes once. An entry is the folder ``pad-KEY`` in
``$TREADSIM_MESH_CACHE``, else ``$TREADSIM_CACHE/meshes`` (``~/.cache/treadsim/meshes``);
``TREADSIM_MESH_CACHE=off`` turns it off. It holds ``pad.xdmf`` + ``pad.h5`` (the dolfinx mesh
with ``cell_tags`` and ``facet_tags``, which every rank reads its share of, without gmsh),
``pad.msh`` (binary gmsh 4, for ``treadsim mesh``'s gmsh exports) and ``pad.json`` (groups,
depths, the first build's facts, the sha256 of each mesh file and of these facts). The folder
is written under a temporary name beside it and renamed into place (atomic on POSIX): a reader
that finds it finds it whole; of two processes that mesh the same pad at once, the first rename
wins and the other's folder is removed. An entry whose files are not those written (truncated,
emptied, edited: ``read_back``) is damaged: the pad is meshed again and the new entry replaces it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
import shutil
import tempfile
from functools import lru_cache
from pathlib import Path

import gmsh

from ..scene import Geometry, Numerics

MESH_FIELDS = ("mesh_size", "elements_across_channel")
"""The ``numerics`` fields that change the mesh."""

XDMF, H5, MSH, FACTS = "pad.xdmf", "pad.h5", "pad.msh", "pad.json"
"""The files of an entry."""
MESH_FILES = (XDMF, H5, MSH)
"""The files whose sha256 pad.json records."""


def cache_dir() -> Path | None:
    """Folder of the cached meshes, or None when ``TREADSIM_MESH_CACHE=off``."""
    from ..physics.tables import cache_dir as tables_dir

    given = os.environ.get("TREADSIM_MESH_CACHE")
    if given == "off":
        return None
    return Path(given) if given else tables_dir() / "meshes"


@lru_cache(maxsize=1)
def code_version() -> str:
    """Hash of the meshing code (this package's .py files) and of gmsh's version."""
    h = hashlib.sha256(gmsh.__version__.encode())
    for path in sorted(Path(__file__).parent.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def mesh_key(g: Geometry, numerics: Numerics) -> str:
    """The cache key of a pad: geometry, mesh settings and code version (hex)."""
    geometry = dataclasses.asdict(g)
    for level in geometry.get("levels") or ():
        if level.get("treatment") == "homogenized":  # not meshed, as an absent level
            level["treatment"] = "absent"
    text = json.dumps({"geometry": geometry,
                       "numerics": {k: getattr(numerics, k) for k in MESH_FIELDS},
                       "code": code_version()}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def entry(key: str) -> Path | None:
    """The folder of the entry under ``key`` (its pad.json there; whole if ``read_back`` says
    so), or None (absent, or the cache off)."""
    folder = cache_dir()
    if folder is None or not (folder / f"pad-{key}" / FACTS).is_file():
        return None
    return folder / f"pad-{key}"


def is_cached(g: Geometry, numerics: Numerics) -> bool:
    """Whether the cache holds this pad's mesh, whole (for ``treadsim plan``)."""
    return read_back(mesh_key(g, numerics), (XDMF, H5))[0] is not None


def _sha256(path: Path) -> str:
    with open(path, "rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


def _seal(data: dict) -> str:
    """The sha256 of an entry's facts but their own ``digest``."""
    rest = {k: v for k, v in data.items() if k != "digest"}
    return hashlib.sha256(json.dumps(rest, sort_keys=True).encode()).hexdigest()


def read_back(key: str, files=MESH_FILES) -> tuple[dict | None, str | None]:
    """The entry under ``key`` as this process sees it: ``(facts, None)`` when it is whole
    (``groups``, ``depth`` with int keys, ``mesh_time_s``), ``(None, None)`` when there is none
    (or the cache is off), ``(None, why)`` when it is damaged: ``pad.json`` unreadable or
    changed, or one of ``files`` missing or not the file written."""
    root = cache_dir()
    folder = root / f"pad-{key}" if root is not None else None
    if folder is None or not folder.is_dir():
        return None, None
    try:
        data = json.loads((folder / FACTS).read_text())
        if data["digest"] != _seal(data):
            return None, f"{folder / FACTS} was changed"
        for name in files:
            if _sha256(folder / name) != data["files"][name]:
                return None, f"{folder / name} is not the file written"
        data["depth"] = {int(k): v for k, v in data["depth"].items()}
        data["groups"] = {str(k): int(v) for k, v in data["groups"].items()}
    except (OSError, ValueError, KeyError, AttributeError, TypeError) as e:
        return None, f"{folder}: unreadable ({type(e).__name__}: {e})"
    return data, None


def store(key: str, write, groups: dict, depth: dict, mesh_time: float) -> Path | None:
    """A new entry under ``key``: ``write(folder)`` puts the mesh files into a temporary
    folder, then ``pad.json`` and the rename. Returns the entry's folder (another process's when
    it renamed first), or None when the cache is off or unwritable (a lost entry costs time,
    not correctness). A damaged entry under ``key`` is replaced. Rank 0 only."""
    folder = cache_dir()
    if folder is None:
        return None
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=folder, prefix=f".pad-{key}-"))
        write(tmp)
        data = {"groups": groups, "depth": {str(k): v for k, v in depth.items()},
                "mesh_time_s": mesh_time,
                "files": {name: _sha256(tmp / name) for name in MESH_FILES}}
        (tmp / FACTS).write_text(json.dumps(data | {"digest": _seal(data)}))
        os.chmod(tmp, 0o755)  # mkdtemp's 0700 would hide it from other users of a shared cache
        _put(tmp, folder / f"pad-{key}", key)
        tmp = None
    except (OSError, RuntimeError):  # renamed first by another process (ENOTEMPTY, EEXIST),
        pass                            # or unwritable (HDF5 raises RuntimeError)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return entry(key)


def _put(tmp: Path, target: Path, key: str) -> None:
    """Rename ``tmp`` to ``target``; a damaged entry there is moved aside and removed. Raises
    OSError when a whole entry is there (another process's; ``tmp`` is left)."""
    try:
        os.rename(tmp, target)
        return
    except OSError:
        if read_back(key)[0] is not None:
            raise
    old = target.with_name(f".{target.name}-damaged-{os.getpid()}")
    try:
        with contextlib.suppress(FileNotFoundError):  # moved aside by another process
            os.rename(target, old)
        os.rename(tmp, target)
    finally:
        shutil.rmtree(old, ignore_errors=True)
