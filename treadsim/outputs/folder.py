"""Output folders: one writer at a time, no silent overwrite, no half-replaced results.

``run_folder`` and ``study_folder`` are collective context managers: rank 0 creates, checks
and locks the folder, and every rank of the communicator gets the same answer (the folder to
write into, or the same ``UserError``), so an ``-o`` that cannot be created ends every rank
with one line instead of leaving the others in a barrier.

The lock is ``DIR/.lock``, held (``flock``) by rank 0 for the whole run or study and removed
at the end; a second process on the same folder is refused at once. ``run --overwrite`` writes
into a hidden sibling ``.NAME.partial-PID`` and swaps it for ``DIR`` when the run ends with its
summary, so ``DIR`` never holds a new ``timeseries.csv`` beside an old ``summary.json``, and a
stopped run leaves it as it was. The siblings a killed run left are removed by the next run
into ``DIR``. The cases of one study
may instead be run by several processes at once (``shared_study_folder``: no lock) and
assembled afterwards (``check_holds_study``).
"""

from __future__ import annotations

import contextlib
import fcntl
import glob
import json
import os
import shutil
from pathlib import Path

from ..errors import UserError

LOCK = ".lock"
STUDY_FILE = "study.json"


class FolderLock:
    """An exclusive, non-blocking ``flock`` on ``folder/.lock`` (holds the owner's pid)."""

    def __init__(self, folder: Path):
        self.path = folder / LOCK
        self.fd: int | None = None

    def acquire(self) -> None:
        """Take the lock, or raise ``UserError`` naming the process that holds it."""
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                owner = os.read(fd, 32).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise UserError(f"{self.path.parent} is in use by another treadsim process "
                                f"(pid {owner}): wait for it to end, or use another -o") from None
            try:  # the holder may have removed the file between our open and our flock
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self.fd = fd

    def release(self) -> None:
        """Remove the lock file and drop the lock (a no-op when not held)."""
        if self.fd is None:
            return
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.path)
        os.close(self.fd)
        self.fd = None


def _entries(folder: Path) -> list[str]:
    return [p.name for p in folder.iterdir() if p.name != LOCK]


def _make(folder: Path) -> bool:
    """Create ``folder`` (and parents); True when it did not exist. Raises ``UserError``."""
    if folder.is_dir():
        return False
    try:
        folder.mkdir(parents=True)
    except FileExistsError:
        if folder.is_dir():  # another process (a shard) made it since the check above
            return False
        raise UserError(f"-o {folder}: exists and is not a folder") from None
    except OSError as e:
        raise UserError(f"-o {folder}: cannot create the output folder: "
                        f"{e.strerror or e}") from None
    return True


def _lock(folder: Path) -> FolderLock:
    lock = FolderLock(folder)
    try:
        lock.acquire()
    except OSError as e:
        raise UserError(f"-o {folder}: cannot write there: {e.strerror or e}") from None
    return lock


def _agree(comm, work):
    """Run ``work()`` on rank 0 and return its value on every rank; a ``UserError`` raised
    there is raised on every rank (collective)."""
    answer = None
    if comm.rank == 0:
        try:
            answer = ("ok", work())
        except UserError as e:
            answer = ("error", str(e))
    if comm.size > 1:
        answer = comm.bcast(answer, root=0)
    if answer[0] == "error":
        raise UserError(answer[1])
    return answer[1]


@contextlib.contextmanager
def run_folder(outdir: Path, comm, overwrite: bool = False):
    """The folder a run writes into (collective); yields the path to hand to the run.

    ``outdir`` must be absent or empty unless ``overwrite``; then the run goes into a hidden
    sibling that replaces ``outdir`` when the run ends with its summary (completed, or failed
    in the solver); stopped (SIGINT/SIGTERM) or after any other error, ``outdir`` is left as
    it was and the sibling removed.

    Raises:
        UserError: ``outdir`` cannot be created, is locked by another process, or is not
            empty without ``overwrite``.
    """
    outdir = Path(outdir)
    state = {}

    def prepare():
        _tidy(outdir)
        state["created"] = _make(outdir)
        state["lock"] = _lock(outdir)
        if _entries(outdir):
            if not overwrite:
                state["lock"].release()
                raise UserError(f"{outdir} is not empty: pass --overwrite to replace it, "
                                "or another -o")
            work = outdir.parent / f".{outdir.name}.partial-{os.getpid()}"
            shutil.rmtree(work, ignore_errors=True)
            work.mkdir()
            return str(work)
        return str(outdir)

    work = Path(_agree(comm, prepare))
    ok = False
    try:
        yield work
        ok = True
        comm.barrier()  # every rank's writers are closed before rank 0 moves the folder
    finally:
        if comm.rank == 0:
            _finish_run(outdir, work, state, ok)


@contextlib.contextmanager
def resume_folder(outdir: Path, comm):
    """The folder of a stopped run to go on with (collective; ``run --resume``): it must
    exist; rank 0 locks it until the end. Raises UserError: no folder, or locked."""
    outdir = Path(outdir)
    state = {}

    def prepare():
        if not outdir.is_dir():
            raise UserError(f"--resume {outdir}: no such folder")
        state["lock"] = _lock(outdir)

    _agree(comm, prepare)
    try:
        yield outdir
    finally:
        if comm.rank == 0:
            state["lock"].release()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's
        pass
    return True


def _tidy(outdir: Path) -> None:
    """Remove the siblings ``.NAME.partial-PID`` and ``.NAME.old-PID`` of ``outdir`` that
    ended processes left (SIGKILL); a set-aside ``old`` one with no ``outdir`` (killed between
    the two renames of ``_finish_run``) is put back as ``outdir``."""
    for p in outdir.parent.glob(f".{glob.escape(outdir.name)}.*-*"):
        kind, _, pid = p.name[len(outdir.name) + 2:].partition("-")
        if kind not in ("partial", "old") or not pid.isdigit() or _alive(int(pid)):
            continue
        if kind == "old" and not outdir.exists():
            with contextlib.suppress(OSError):
                os.rename(p, outdir)
            continue
        shutil.rmtree(p, ignore_errors=True)


def _finish_run(outdir: Path, work: Path, state: dict, ok: bool) -> None:
    """Rank 0, at the end of a run: swap a partial folder in, tidy up, drop the lock."""
    try:
        if work != outdir:
            if ok or (work / "summary.json").is_file():
                old = outdir.parent / f".{outdir.name}.old-{os.getpid()}"
                os.rename(outdir, old)  # the lock file goes with it; it is still held
                os.rename(work, outdir)
                shutil.rmtree(old, ignore_errors=True)
            else:
                shutil.rmtree(work, ignore_errors=True)
    finally:
        state["lock"].release()
        if not ok and state.get("created") and outdir.is_dir() and not any(outdir.iterdir()):
            outdir.rmdir()  # nothing was written: leave no folder behind


@contextlib.contextmanager
def study_folder(outdir: Path, comm, resume: bool, study_path: Path):
    """The locked folder of a study (collective); rank 0 holds the lock until the end.

    Refused: an ``outdir`` that cannot be created or is locked; one that holds a study
    without ``resume``; one that holds another study file's study (``study.json``), or is
    not empty and holds no study, with ``resume``.
    """
    outdir = Path(outdir)
    state = {}
    mine = str(Path(study_path).resolve())

    def prepare():
        state["created"] = _make(outdir)
        state["lock"] = _lock(outdir)
        try:
            _check_study(outdir, resume, mine)
        except UserError:
            state["lock"].release()
            raise

    _agree(comm, prepare)
    try:
        yield outdir
    finally:
        if comm.rank == 0:
            state["lock"].release()


def _check_study(outdir: Path, resume: bool, mine: str) -> None:
    marker = outdir / STUDY_FILE
    if not marker.is_file():
        if _entries(outdir):
            raise UserError(f"{outdir} is not empty and holds no study ({STUDY_FILE}): "
                            "use another -o")
        return
    if not resume:
        raise UserError(f"{outdir} holds a study already: pass --resume to finish it, "
                        "or another -o")
    try:
        stored = json.loads(marker.read_text())
        theirs = stored.get("study_file") or str(Path(stored["study"]).resolve())
    except (ValueError, KeyError, TypeError, AttributeError, UnicodeDecodeError):
        raise UserError(f"{marker} is damaged: cannot tell which study the folder holds; "
                        "use another -o") from None
    if theirs != mine:
        raise UserError(f"{outdir} holds the study {theirs}, not {mine}: use another -o")


@contextlib.contextmanager
def shared_study_folder(outdir: Path, comm, study_path: Path):
    """The folder of a study that several processes run at once (``--case``, ``--shard``;
    collective): created when absent, no lock taken (each case is published whole by a
    rename, ``treadsim/study.py``). Refused: an ``outdir`` that cannot be created, one that
    holds another study file's study, or one that holds files but no study (hidden files
    aside: the study.json of another shard on its way in)."""
    outdir = Path(outdir)
    mine = str(Path(study_path).resolve())

    def prepare():
        _make(outdir)
        if (outdir / STUDY_FILE).is_file() or \
                any(not name.startswith(".") for name in _entries(outdir)):
            _check_study(outdir, True, mine)

    _agree(comm, prepare)
    yield outdir


def check_holds_study(outdir: Path, study_path: Path) -> None:
    """UserError unless ``outdir`` holds the study of ``study_path`` (``--merge``)."""
    outdir = Path(outdir)
    if not (outdir / STUDY_FILE).is_file():
        raise UserError(f"{outdir} holds no study ({STUDY_FILE}): run the study (or its "
                        "shards) into it first")
    _check_study(outdir, True, str(Path(study_path).resolve()))
