"""The ``treadsim`` command line: argument parsing and one-line user errors, nothing else.

Each sub-command validates its input files first, then hands over to the module that does the
work. Arguments after ``--`` that start with ``-`` are PETSc options. Messages go through the
``treadsim`` logger (``-v`` debug, ``-q`` warnings only); SIGINT/SIGTERM stop a run between
steps (``treadsim.interrupt``); the exit codes are in ``EXIT_CODES``.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from .errors import SceneError, UserError

MESH_FORMATS = ("msh", "xdmf", "vtu", "png")
PETSC_HELP = ("PETSc options go after '--', e.g. 'treadsim run SCENE -- -snes_monitor "
              "-ksp_converged_reason'; they override the scene's numerics.petsc_options.")
EXIT_CODES = ("Exit codes: 0 done, 2 bad input (one line naming the field), 3 the solver could "
              "not go on, 130/143 stopped by SIGINT/SIGTERM (finished rows are kept), 1 an "
              "internal error.")


def _formats(text: str) -> list[str]:
    formats = [f.strip() for f in text.split(",") if f.strip()]
    for f in formats:
        if f not in MESH_FORMATS:
            raise SceneError("--format", f, "must be a comma list of " + ",".join(MESH_FORMATS))
    return formats


class _Parser(argparse.ArgumentParser):
    """argparse's parser with a one-line error (``prog: error: ...``, exit 2) instead of the
    usage text and the error: bad input is one line (README)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _common() -> argparse.ArgumentParser:
    """``-v`` / ``-q``, accepted before and after the sub-command."""
    p = _Parser(add_help=False)
    g = p.add_mutually_exclusive_group()
    g.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                   help="debug messages, and the traceback of an internal error")
    g.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                   help="only warnings and errors")
    return p


def _scene_command(sub, name: str, help: str, output: str | None = None, epilog: str = ""):
    """A sub-command that takes a scene file, ``--set KEY=VALUE`` and (if ``output``) ``-o``."""
    p = sub.add_parser(name, help=help, description=help, epilog=epilog, parents=[_common()])
    p.add_argument("scene", help="scene file (TOML)", **({"nargs": "?"} if name == "run" else {}))
    if output:
        p.add_argument("-o", "--output", default=output,
                       help=f"output folder (default: {output})")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene field, e.g. fluid.viscosity=1e-3")
    return p


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="treadsim", parents=[_common()], epilog=EXIT_CODES,
        description="Squeeze-out of fluid from soft contacts with hierarchical drainage "
                    "channels. " + PETSC_HELP)
    p.add_argument("--version", action="store_true", help="print versions and exit")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    m = _scene_command(sub, "mesh", "build the scene's pad and export its mesh", "results/mesh")
    m.add_argument("--format", default="msh,xdmf,vtu,png",
                   help="comma list of msh, xdmf, vtu, png (default: all)")
    _scene_command(sub, "surface", "plot and tabulate the roughness closures of a scene",
                   "results/surface")
    r = _scene_command(sub, "run", "solve the squeeze-out of a scene", "results/run",
                       epilog=PETSC_HELP + " " + EXIT_CODES)
    r.add_argument("--outputs", choices=("full", "minimal"), default="full",
                   help="minimal: timeseries.csv and summary.json only, no plots and no field "
                        "snapshots (default: full)")
    r.add_argument("--overwrite", action="store_true",
                   help="replace a non-empty output folder (at the end of the run; until then "
                        "the old results stay as they are)")
    r.add_argument("--resume", metavar="DIR",
                   help="go on with the stopped run in DIR from its last checkpoint (written "
                        "at each time.outputs time, every 10 min and when stopped), with the "
                        "same number of ranks; takes no SCENE, -o, --set or --overwrite")
    _scene_command(sub, "plan", "effects, mesh, method and estimated cost, without solving (of "
                   "a scene, or of each case of a study file and their total)")
    _scene_command(sub, "convergence", "accuracy against wall time over a ladder of numerical "
                   "choices", "results/convergence")

    what = "run a parameter sweep (spread over ranks under mpiexec)"
    st = sub.add_parser("study", help=what, description=what, parents=[_common()],
                        epilog=PETSC_HELP.replace("run SCENE", "study STUDY") + " " + EXIT_CODES)
    st.add_argument("study", help="study file (TOML)")
    st.add_argument("-o", "--output", default="results/study",
                    help="output folder (default: results/study)")
    st.add_argument("--outputs", choices=("full", "minimal"), default="full",
                    help="minimal: each case writes timeseries.csv and summary.json only, no "
                         "plots and no field snapshots (big studies; default: full)")
    st.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a field of the study's base scene, e.g. "
                         "numerics.mesh_size=2 (the sweep's keys still apply over it)")
    st.add_argument("--resume", action="store_true",
                    help="finish a stopped study: skip finished cases, redo unfinished ones")
    st.add_argument("--list", action="store_true",
                    help="print the case ids (of --case or --shard if given), one per line, "
                         "in the study's order, and exit")
    st.add_argument("--case", action="append", default=[], metavar="ID",
                    help="run only this case (repeatable, or a comma list of ids); other "
                         "processes may run other cases into the same -o at once")
    st.add_argument("--shard", metavar="I/N",
                    help="run only every N-th case from the I-th (1 <= I <= N), e.g. "
                         "$SLURM_ARRAY_TASK_ID/N; other processes may run the other shards "
                         "into the same -o at once")
    st.add_argument("--merge", action="store_true",
                    help="run nothing: assemble results.csv and report.md in -o from the "
                         "finished cases, and list the missing ones")
    return p


def _versions() -> str:
    """``treadsim --version``: every library a result depends on (``outputs.provenance``)."""
    from .outputs.provenance import versions

    return "\n".join(f"{k} {v}" for k, v in versions().items())


def _fem() -> None:
    """Import the FEniCSx stack, then take SIGINT/SIGTERM back from PETSc's initialisation
    (which installs its own SIGTERM handler in C)."""
    from . import fem, interrupt  # noqa: F401

    interrupt.install()


def check_output_folder(path: Path) -> None:
    """UserError unless ``path`` is a folder, or can be made one, that we may write into; a
    probe folder is made and removed in it (or in its nearest existing parent)."""
    import tempfile

    try:
        if path.exists() and not path.is_dir():
            raise UserError(f"-o {path}: is a file, not a folder")
    except OSError as e:  # a name the file system refuses (too long, ...)
        raise UserError(f"-o {str(path)[:80]}...: not a usable folder name ({e.strerror})") \
            from None
    parent = path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise UserError(f"-o {path}: {parent} is a file, not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".treadsim-probe-", dir=parent))
    except OSError as e:
        raise UserError(f"-o {path}: cannot write into {parent} ({e.strerror})") from None


def _check_petsc_args(words: list[str]) -> None:
    """SceneError naming the first PETSc option after ``--`` whose type PETSc does not know, or
    whose tolerance or iteration count is no number >= 0 (``scene._check_petsc_option``; 0
    makes a solve fail on purpose)."""
    from .scene import _check_petsc_option
    from .solvers.options import parse_command_line

    for name, text in parse_command_line(words).items():
        value = text
        for kind in (int, float):
            try:
                value = kind(text)
                break
            except ValueError:
                pass
        _check_petsc_option(f"-{name}", name, value, zero=True)


def _warn_ignored(*scenes) -> None:
    """On rank 0, one warning line for each field the scenes set but nothing uses
    (``scene.ignored_fields``), each once."""
    from .scene import ignored_fields

    if _rank() == 0:
        for line in dict.fromkeys(line for s in scenes for line in ignored_fields(s)):
            logging.getLogger("treadsim").warning(line)


def _run(args, petsc_args: list[str]) -> None:
    from .scene import load_scene

    if getattr(args, "output", None) == "":
        raise UserError("-o '': give a folder name (an empty one would write into the current "
                        "folder; -o . says so)")
    if getattr(args, "output", None) and not getattr(args, "list", False):
        check_output_folder(Path(args.output))
    _check_petsc_args(petsc_args)

    if args.command == "mesh":
        formats = _formats(args.format)
        from .problem import resolve

        scene = load_scene(args.scene, args.set)
        _warn_ignored(scene)
        scene = resolve(scene).scene
        from .geometry.export import mesh_command

        mesh_command(scene, Path(args.output), formats)
    elif args.command == "surface":
        scene = load_scene(args.scene, args.set)
        from .outputs.headline import surface_headline
        from .outputs.surface_report import surface_command

        summary = surface_command(scene, Path(args.output))
        _say(args.output, surface_headline(summary))
    elif args.command == "run":
        if args.resume is not None:
            given = [name for name, on in (("SCENE", args.scene), ("--set", args.set),
                                           ("--overwrite", args.overwrite),
                                           ("--outputs", args.outputs != "full"),
                                           ("-o", args.output != "results/run")) if on]
            if given:
                raise UserError(f"--resume {args.resume}: goes on with the run stored there: "
                                f"give no {', '.join(given)}")
            args.output = args.resume
        elif args.scene is None:
            raise UserError("SCENE is required (a scene file), or --resume DIR")
        scene = None if args.resume else load_scene(args.scene, args.set)
        if scene is not None:
            _warn_ignored(scene)
        _fem()
        from .fem import MPI
        from .outputs.folder import resume_folder, run_folder
        from .outputs.headline import run_headline
        from .run import resume_command, run_command

        if args.resume:
            with resume_folder(Path(args.resume), MPI.COMM_WORLD) as work:
                summary = resume_command(work, petsc_args).summary
        else:
            with run_folder(Path(args.output), MPI.COMM_WORLD, args.overwrite) as work:
                summary = run_command(scene, work, petsc_args, args.set, args.outputs).summary
        wall = summary["wall_time_s"]
        _say(args.output, run_headline(summary), [
            f"wall time: set-up {wall['setup']:.3g} s, solve {wall['solve']:.3g} s, "
            f"{summary['steps']} steps, method {summary['effects']['method']['choice']}",
            "PETSc options: " + " ".join(f"-{k} {v}".strip() for k, v in
                                         summary["provenance"]["petsc_options"]["solver"].items())])
    elif args.command == "plan":
        from .plan import plan_command
        from .scene import read_toml

        if "sweep" in read_toml(args.scene):  # a study file: each case's plan
            from .study import load_study, plan_study_command

            plan_study_command(load_study(args.scene, args.set))
        else:
            scene = load_scene(args.scene, args.set)
            _warn_ignored(scene)
            plan_command(scene)
    elif args.command == "convergence":
        scene = load_scene(args.scene, args.set)
        _warn_ignored(scene)
        _fem()
        from .convergence import convergence_command

        convergence_command(args.scene, scene, Path(args.output), args.set)
    elif args.command == "study":
        _study(args, petsc_args)


def _study(args, petsc_args: list[str]) -> None:
    """``treadsim study``: the study checked, then listed, merged or run."""
    from .study import load_study, merge_study, run_study, select_cases

    if args.merge and (args.case or args.shard is not None or args.resume or args.list):
        raise SceneError("--merge", True, "assembles every finished case: give it without "
                         "--case, --shard, --resume and --list")
    study = load_study(args.study, args.set)
    _warn_ignored(*(c.scene for c in study.cases))
    selection = select_cases(study, args.case, args.shard)
    if args.list:
        if _rank() == 0:
            print("\n".join(c.case_id for c in (study.cases if selection is None
                                                 else selection)), flush=True)
    elif args.merge:
        if _rank() == 0:
            merge_study(study, Path(args.output))
    else:
        _fem()
        run_study(study, Path(args.output), args.resume, petsc_args, selection, args.outputs)


def _rank() -> int:
    """This process's MPI rank, so that errors print once: from mpi4py when it has started,
    else from the launcher's environment (MPICH's PMI_RANK, Open MPI's OMPI_COMM_WORLD_RANK)."""
    import os

    mpi = sys.modules.get("mpi4py.MPI")
    if mpi is not None and mpi.Is_initialized():
        return mpi.COMM_WORLD.rank
    return int(os.environ.get("PMI_RANK", os.environ.get("OMPI_COMM_WORLD_RANK", "0")))


def _say(outdir, lines: list[str], details: list[str] = ()) -> None:
    """On rank 0: where the results are and their headline (INFO: hidden by -q), then the
    ``details`` (DEBUG: shown by -v)."""
    if _rank() != 0:
        return
    log = logging.getLogger("treadsim")
    log.info(f"results: {Path(outdir)}/")
    for line in lines:
        log.info(line)
    for line in details:
        log.debug(line)


class _ByLevel(logging.Handler):
    """INFO and DEBUG to stdout as they are; warnings and errors to stderr, prefixed."""

    def __init__(self, prefix: str):
        super().__init__()
        self.prefix = prefix

    def emit(self, record: logging.LogRecord) -> None:
        if record.levelno >= logging.WARNING:
            print(f"{self.prefix}{record.levelname.lower()}: {record.getMessage()}",
                  file=sys.stderr, flush=True)
        else:
            print(record.getMessage(), flush=True)


def _logging(args) -> None:
    """The ``treadsim`` logger: INFO by default, DEBUG with -v, WARNING with -q, on every rank
    (the code logs where a message belongs: rank 0, or a study group's leader)."""
    log = logging.getLogger("treadsim")
    for h in list(log.handlers):
        log.removeHandler(h)
    log.addHandler(_ByLevel(f"treadsim {args.command}: "))
    log.propagate = False
    level = logging.DEBUG if getattr(args, "verbose", False) else \
        logging.WARNING if getattr(args, "quiet", False) else logging.INFO
    log.setLevel(level)


def _quiet_stdout() -> None:
    """After a closed pipe (``treadsim plan ... | head -1``): the rest goes to /dev/null, so
    that Python's last flush at exit raises nothing either."""
    import os

    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def main(argv: list[str] | None = None) -> int:
    """The ``treadsim`` command; returns the exit code (``EXIT_CODES``)."""
    from . import interrupt

    argv = list(sys.argv[1:] if argv is None else argv)
    petsc_args: list[str] = []
    if "--" in argv:
        i = argv.index("--")
        argv, petsc_args = argv[:i], argv[i + 1:]
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        if args.version:
            print(_versions(), flush=True)
            return 0
        if args.command is None:
            parser.print_help()
            return 2
        interrupt.install()
        _logging(args)
        return _guarded(args, petsc_args)
    except BrokenPipeError:
        _quiet_stdout()
        return 0


def _guarded(args, petsc_args: list[str]) -> int:
    """``_run`` with every way it can end turned into one line and an exit code."""
    from . import interrupt

    try:
        _run(args, petsc_args)
        sys.stdout.flush()
    except interrupt.Interrupted as e:
        if _rank() == 0:
            print(f"treadsim {args.command}: interrupted", file=sys.stderr, flush=True)
        return e.exit_code
    except UserError as e:
        if _rank() == 0:
            print(f"treadsim {args.command}: error: {e}", file=sys.stderr, flush=True)
        return e.exit_code
    except (BrokenPipeError, KeyboardInterrupt):
        raise
    except Exception as e:  # noqa: BLE001 - an internal error: one line, or -v's traceback
        if getattr(args, "verbose", False):
            raise
        text = str(e).splitlines()[0] if str(e) else ""
        print(f"treadsim {args.command}: internal error on rank {_rank()}: "
              f"{type(e).__name__}: {text} (run with -v for the traceback)",
              file=sys.stderr, flush=True)
        return 1
    return 0
