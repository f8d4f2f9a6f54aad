"""``treadsim run``: solve one scene and write its output folder; ``treadsim.run(scene)``.

One driver for every method: ``solve_problem`` builds the pad, the scene's block model
(``treadsim/solvers/blocks.py``: the rigid plate, the Winkler layer) or the reduced method,
steps it (``solvers.integrate``, or the reduced ODE) and hands each accepted level to the one
writer, ``treadsim.outputs.run_output.RunOutput`` (``timeseries.csv`` flushed per row,
snapshots at ``time.outputs``, ``summary.json``, plots). The folder is made only after the
scene validated and the mesh was built. It returns a ``RunResult``: the time series as numpy
arrays and the summary. This module is also callable: ``treadsim.run(scene, outdir=None)``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import json
import sys
import time
import types
from pathlib import Path
from .fem import MPI, PETSc, dolfinx  # noqa: F401 - import order (treadsim.fem)
from .errors import SceneError


@dataclasses.dataclass
class RunResult:
    """What a run gives back.

    Attributes:
        summary: the content of summary.json.
        series: column of timeseries.csv -> numpy array (SI; NaN where a value is absent).
        outdir: the output folder, or None when nothing was written.
    """

    summary: dict
    series: dict
    outdir: Path | None


def run_command(scene, outdir: Path, petsc_args: list[str], overrides=(),
                outputs: str = "full") -> RunResult:
    """``treadsim run``: ``run_scene`` on every rank of COMM_WORLD, with a progress display
    and checkpoints (``treadsim/checkpoint.py``) that name the scene file (``scene.source``),
    its ``--set`` ``overrides`` and ``--outputs``."""
    origin = {"scene_file": str(Path(scene.source).resolve()), "overrides": list(overrides),
              "outputs": outputs}
    return run_scene(scene, outdir, MPI.COMM_WORLD, petsc_args, checkpoint=origin,
                     outputs=outputs)


def resume_command(outdir: Path, petsc_args: list[str]) -> RunResult:
    """``treadsim run --resume DIR``: the run of DIR's last checkpoint, on from there (its
    scene and PETSc options), on every rank of COMM_WORLD.

    Raises:
        UserError: DIR holds no checkpoint, or one of another number of ranks or another
            partition, or PETSc options are given (the run keeps its own).
    """
    from .checkpoint import Resume, same_scene
    from .errors import UserError
    from .scene import load_scene

    comm = MPI.COMM_WORLD
    state = Resume.read(outdir, comm)
    info = state.info
    if petsc_args:
        raise UserError(f"--resume {outdir}: the run goes on with its own PETSc options "
                        f"({' '.join(info['petsc_args']) or 'none'}): give none after --")
    try:
        scene = load_scene(info["scene_file"], info["overrides"])
    except UserError as e:
        raise UserError(f"--resume {outdir}: its scene file does not load any more: {e}") \
            from None
    if not same_scene(scene, info["scene"]):
        raise UserError(f"--resume {outdir}: the scene file {info['scene_file']} changed "
                        "since the run started: restore it, or start a new run")
    origin = {k: info[k] for k in ("scene_file", "overrides")}
    origin["outputs"] = info.get("outputs", "full")
    return run_scene(scene, outdir, comm, info["petsc_args"], checkpoint=origin,
                     resume=state, outputs=origin["outputs"])


def run(scene, outdir: Path | None = None, *, comm=None, petsc_args: list[str] = (),
        progress: bool = False) -> RunResult:
    """Run a validated scene (``treadsim.load_scene``); write its folder when ``outdir``
    is given, else nothing. ``comm`` defaults to COMM_WORLD."""
    return run_scene(scene, None if outdir is None else Path(outdir), comm or MPI.COMM_WORLD,
                     list(petsc_args), progress)


def run_scene(scene, outdir: Path | None, comm, petsc_args: list[str], progress: bool = True,
              checkpoint: dict | None = None, resume=None, outputs: str = "full",
              **solve_options) -> RunResult:
    """Run ``scene`` on ``comm`` and write its output into ``outdir`` (None: nothing).

    The problem (``treadsim.problem.resolve``) picks the block model (rigid or compliant)
    and the method (reduced or full); ``solve_problem`` runs them.

    Args:
        scene: a validated ``treadsim.scene.Scene``.
        outdir: output folder (created after the mesh is built), or None.
        comm: the MPI communicator of this run.
        petsc_args: PETSc options from the command line, e.g. ``["-snes_monitor"]``.
        progress: show a progress bar on rank 0 for runs longer than a few seconds.
        checkpoint: write checkpoints into ``outdir`` (time-stepped methods;
            ``treadsim/checkpoint.py``) that load the scene again by this: ``scene_file``
            and ``overrides`` (``load_scene``'s arguments); None: none.
        resume: a ``treadsim.checkpoint.Resume`` of this scene's run to go on from.
        outputs: ``full`` (every file of docs/outputs.md) or ``minimal`` (timeseries.csv and
            summary.json only: no plot, no field snapshot; for big studies).
        solve_options: ``pad``, ``modulus_scale`` of ``solve_problem`` (tests).

    Raises:
        UserError: a scene the solvers cannot serve, or a step that cannot be taken
            (``StepFailure``; everything up to it is written first), or rows holding NaN or
            inf (``StepFailure``; summary.json says failed).
        Interrupted: SIGINT/SIGTERM between two steps (the rows so far are written).
    """
    from .problem import resolve

    if checkpoint is not None and outdir is not None:
        solve_options["checkpoint"] = checkpoint | {
            "scene": json.loads(json.dumps(scene.to_dict(), default=str)),
            "petsc_args": list(petsc_args)}
    problem = resolve(scene)
    scene, effects = problem.scene, problem.effects
    homogenized = [lv for lv in scene.geometry.levels if lv.treatment == "homogenized"]
    if homogenized and effects["method"]["choice"] != "reduced":
        raise SceneError("geometry.levels.treatment", "homogenized", "homogenized levels are "
                         "solved by the reduced method only (so far): set effects.block = "
                         "'rigid' and numerics.method = 'auto'")
    result = solve_problem(problem, outdir, comm, petsc_args, progress, resume=resume,
                           minimal=outputs == "minimal", **solve_options)
    # the block closed its PETSc objects; the rest of the run's (a homogenized level's cell
    # problems, a modulus solve) are freed here on every rank, also where a reference cycle
    # holds them, not at some later allocation of one rank while the others wait elsewhere
    # (a 2-rank hang under Open MPI)
    gc.collect()
    return result


def solve_problem(problem, outdir: Path | None, comm, petsc_args: list[str],
                  progress: bool = True, *, pad=None, modulus_scale: float = 1.0,
                  checkpoint: dict | None = None, resume=None, minimal: bool = False
                  ) -> RunResult:
    """Solve a resolved problem and write its output: the one run driver.

    Args:
        problem: a ``treadsim.problem.Problem`` (``scene``, ``closures``, ``effects``, every
            ``auto`` decided).
        outdir: output folder, or None to write nothing.
        comm: the MPI communicator.  petsc_args: PETSc words of the command line.
        progress: the progress bar on rank 0.
        pad: a ``PadMesh`` to use instead of ``build_pad`` (tests).
        modulus_scale: factor on a compliant layer's effective moduli (tests).
        checkpoint: write checkpoints (time-stepped methods), with this to resume from them:
            ``scene_file``, ``overrides``, ``scene`` (the scene's ``to_dict`` as JSON data, to
            check the file against) and ``petsc_args``.
        resume: a ``treadsim.checkpoint.Resume`` to go on from.
        minimal: write the time series and the summary only (no plots, no snapshots).

    Raises:
        StepFailure: after every accepted level was written, with summary.json (also when
            a row holds NaN or inf: summary.json says failed).
        Interrupted: after every accepted level was written (no summary).
    """
    from .outputs import run_output
    from .solvers.integrate import StepFailure, Stats, integrate
    from .solvers.options import apply_global_options
    from .solvers.structures import film_model, film_setting

    wall0 = time.perf_counter()
    scene, closures, effects = problem.scene, problem.closures, dict(problem.effects)
    t0, t_end, u0 = scene.time.start, scene.time.end, scene.load.initial_separation
    if pad is None:
        from .geometry import build_pad

        pad = build_pad(scene.geometry, scene.numerics, comm)
    apply_global_options(petsc_args)
    reduced = effects["method"]["choice"] == "reduced"
    block = film_model(film_setting(scene, closures, effects, pad, petsc_args, modulus_scale),
                        effects["method"]["choice"], effects["block"]["choice"])
    with _closed_at_the_end(block):
        effects["block"] = _block_effect(scene, effects["block"], block)
        output = run_output.RunOutput(outdir, comm, block, scene.load.nominal_pressure,
                                      (t0, t_end), scene.time.outputs, progress, minimal)
        stats, status, failure = Stats(), "completed", None
        keeper, loop = None, None
        if checkpoint is not None and outdir is not None and not reduced:
            from .checkpoint import Checkpointer

            keeper = Checkpointer(outdir, comm, block, output, checkpoint,
                                  resume.info if resume else None)
        if resume is not None:
            loop = resume.restore(block, stats)
            output.restore(resume.tree["output"], resume.snapshots, resume.arrays)
        wall_setup = time.perf_counter() - wall0

        def on_step(level):
            output.add(level, block.row(level))
            if level.output:
                output.snapshot(level.t, block.fields(level))
                if keeper is not None and output.snapshots:
                    keeper.snapshot(output.kept - 1, level.t, output.snapshot_arrays())

        try:
            if reduced:
                n = scene.numerics
                levels, steps = block.integrate(u0, t0, t_end, n.time_tolerance,
                                                n.table_tolerance, n.table_points,
                                                scene.time.outputs,
                                                _sliding_samples(scene, effects))
                for level in levels:
                    output.add(level, block.row(level))
                for level in levels:
                    if level.output:
                        output.snapshot(level.t, block.fields(level))
                stats = Stats(steps=steps, ksp_iterations=block.table.ksp_iterations)
            else:
                integrate(block, u0, t0, t_end, scene.time.outputs,
                          _step_control(scene, effects), on_step, stats, checkpoint=keeper,
                          resume=loop)
        except StepFailure as e:
            status, failure = "failed", e
        finally:
            output.close()
        if not output.rows:
            raise failure
        wall_solve = time.perf_counter() - wall0 - wall_setup
        summary = run_output.summary(scene, closures, effects, output.rows, stats, status, failure,
                                     comm, {"setup": wall_setup, "solve": wall_solve,
                                            "total": wall_setup + wall_solve},
                                     block.dofs, block.facts() | _mesh_facts(pad),
                                     _given_options(block))
        if resume is not None:
            summary["resumed"] = {"at_s": [*resume.info["resumed_at_s"], resume.info["time_s"]],
                                  "wall_before_s": resume.info["wall_s"]}
        output.finish(summary, closures.has_area)
        if keeper is not None:
            keeper.remove()
        if failure is not None:
            raise failure
        if summary["status"] != "completed":
            raise StepFailure(summary["failure"])
        return RunResult(summary, output.series(), output.outdir)


@contextlib.contextmanager
def _closed_at_the_end(block):
    """``block.close()`` when the run ends, and at a failure or a stop that every rank shares
    (``StepFailure``, ``Interrupted``); not at an error of one rank, where the collective
    destruction would wait for ranks that are elsewhere (the error ends them all:
    ``treadsim.cli``)."""
    from .interrupt import Interrupted
    from .solvers.integrate import StepFailure

    try:
        yield
    except (StepFailure, Interrupted):
        block.close()
        raise
    block.close()


def _mesh_facts(pad) -> dict:
    """summary.json's ``mesh``: where the mesh came from (``meshed``, ``cache``: the mesh cache
    of geometry/cache.py, ``file``: geometry.mesh_file), its triangles and set-up times, s."""
    i = pad.info
    return {"mesh": {"source": i.get("mesh_source", "given"), "elements": i.get("element_count"),
                     "mesh_time_s": i.get("mesh_time_s"),
                     "distribute_time_s": i.get("distribute_time_s")}}


def _step_control(scene, effects):
    """Step rules: the scene's tolerance; under sliding the start is hit and the steps after
    it are capped at ``L / (U STEPS_PER_SLIDING_LENGTH)``."""
    from .scene import STEPS_PER_SLIDING_LENGTH
    from .solvers.stepping import StepControl

    control = StepControl(tolerance=scene.numerics.time_tolerance)
    if effects["sliding"]["choice"] == "none":
        return control
    scale = effects["sliding"]["numbers"]["sliding_time_scale_s"]
    return dataclasses.replace(control, sliding_start=scene.sliding.start,
                               sliding_step=scale / STEPS_PER_SLIDING_LENGTH)


def _sliding_samples(scene, effects) -> list[float]:
    """Sample times (s) of a reduced run that slides: the onset, a break-loose sample
    ``L / (U BREAK_LOOSE_FRACTION)`` after it, then every ``L / (U STEPS_PER_SLIDING_LENGTH)``
    (the rows the full method gives), so the friction against distance is resolved."""
    from .scene import STEPS_PER_SLIDING_LENGTH

    if effects["sliding"]["choice"] == "none":
        return []
    scale, start = effects["sliding"]["numbers"]["sliding_time_scale_s"], scene.sliding.start
    step = scale / STEPS_PER_SLIDING_LENGTH
    count = int((scene.time.end - start) / step)
    return [start, start + scale / BREAK_LOOSE_FRACTION,
            *(start + step * k for k in range(1, count + 1))]


BREAK_LOOSE_FRACTION = 1e4
"""The reduced method's first sample after the sliding start is ``L / U`` over this."""


def _block_effect(scene, block_effect: dict, block) -> dict:
    """The block's entry of summary.json's effects; a compliant layer adds its Winkler
    deflection (m) and each block's area (m^2), mean psi (m^2), modulus (Pa), deflection."""
    numbers = block.structure_numbers()
    if not numbers:
        return block_effect
    numbers["initial_separation_m"] = scene.load.initial_separation
    return {**block_effect,
            "numbers": {**block_effect.get("numbers", {}), **numbers}}


class _CallableModule(types.ModuleType):
    """This module, callable as ``treadsim.run(scene, outdir=None)`` (the package attribute
    ``treadsim.run`` is this module once imported, so the module itself is the function)."""

    def __call__(self, scene, outdir=None, **kwargs) -> RunResult:
        return run(scene, outdir, **kwargs)


sys.modules[__name__].__class__ = _CallableModule


def _given_options(block) -> dict | None:
    """The PETSc options the block's solver was given (the reduced method's: its table's)."""
    return block.given_options()
