"""``treadsim plan SCENE``: effects with reasons, mesh, dofs, method and an estimated run
time, in a few seconds, without meshing or solving.

The time estimate is a cost model of a serial run on an idle 2-core machine of this kind, i.e.
of the run's CPU time (on a shared machine its wall time is larger by the load; the test,
tests/test_plan_cost.py, compares with the CPU time of the same command). Its parts, each
measured in CPU seconds by ``benchmarks/plan_costs.py`` (2026-12-16, MUMPS and GAMG of the
wheel's PETSc, one thread):

- ``START_SECONDS``: Python with dolfinx/PETSc/MPI imported and the scene read (pint);
- ``SPECTRAL_CLOSURE_SECONDS``: the Persson and Bruggeman tables of a spectral surface from
  their disk cache (exponential closures cost nothing);
- ``JIT_SECONDS``: the forms, compiled (empty dolfinx cache) or loaded;
- meshing, ``MESH_SECONDS_PER_ELEMENT`` (gmsh and the distribution of the mesh), or
  ``CACHED_MESH_SECONDS_PER_ELEMENT`` when the mesh cache (geometry/cache.py) holds the pad;
- the solves: one sparse solve of ``n`` unknowns costs ``SECONDS_PER_DOF[solver] * n``; the
  reduced method makes ``TABLE_SOLVES`` of them when channels are resolved (one otherwise), the
  full method ``scene.STEPS_PER_DECADE`` steps per decade of time (``LAYER_STEPS_PER_DECADE``
  for a compliant or elastic block) plus, after a sliding start,
  ``scene.STEPS_PER_SLIDING_LENGTH`` per block length slid, each ``NEWTON_PER_STEP`` solves;
- the elastic block's 3D body (``elastic_body_cost``; measured 2026-12-16 with a box body
  and in Block1/Block4 runs, docs/elastic.md): ``ELASTIC_DOFS_PER_TRIANGLE`` P2-P1 unknowns per
  film triangle, one MUMPS factorization (``ELASTIC_FACTOR_SECONDS_PER_DOF``), and per step
  ``COUPLING_ITERATIONS_PER_STEP`` coupling iterations, each one back-substitution
  (``ELASTIC_SOLVE_SECONDS_PER_DOF``) and one film solve of ``NEWTON_PER_COUPLING`` Newton
  iterations;
- ``OUTPUT_SECONDS``: summary.json and the plots (matplotlib).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from .scene import STEPS_PER_DECADE, STEPS_PER_SLIDING_LENGTH, estimated_steps

SECONDS_PER_DOF = {"direct": 2.3e-6, "iterative": 4e-6}
"""CPU s per unknown of one resistance solve: MUMPS LU (refactorised, the symbolic analysis
reused; measured 2.2e-6 at 43k P1 dofs, 2.5e-6 at 156k, 2.9e-6 at 1.2M P2) and CG + GAMG
(2.6e-6, 3.6e-6, 4.8e-6), benchmarks/scale.py."""
SECONDS_PER_SOLVE = 1.5e-3
"""CPU s of one Newton iteration besides its linear solve: the residual's and Jacobian's
assembly and the SNES's Python callbacks (Block1's full method, 255 unknowns: ~750 solves
took 1.8 s of its 4.0 s, where the per-unknown cost gives 0.44 s)."""
MESH_SECONDS_PER_ELEMENT = 2.3e-5
CACHED_MESH_SECONDS_PER_ELEMENT = 8e-6
LAYER_STEPS_PER_DECADE = 11
"""Steps per decade of a compliant or elastic block's run (Block1, Block4 to 1e3-2e3 s from
1e-6 s: 90-103 steps over 9-9.3 decades)."""
NEWTON_PER_STEP = 3
ELASTIC_DOFS_PER_TRIANGLE = 3 * (2 + 4 * 4) + 0.5 * (4 + 1)
"""P2-P1 unknowns of the body per film triangle, ``ELASTIC_LAYERS`` = 4 structured layers of
three tetrahedra per prism: ``2 + 4 L`` P2 nodes (3 components) and ``(L + 1) / 2`` P1 nodes per
triangle, boundary nodes aside (measured 58-67 on Block1 and Block4 at mesh sizes 0.5-4)."""
ELASTIC_MESH_SECONDS_PER_TRIANGLE = 12 * 1.4e-5
"""CPU s of the body's gmsh extrusion and distribution per film triangle (12 tetrahedra each,
1.4e-5 s per tetrahedron: Block4 at mesh size 1, 91,752 tetrahedra in 1.3 s)."""
ELASTIC_FACTOR_SECONDS_PER_DOF = 8.6e-5
"""CPU s per body unknown of the assembly and MUMPS factorization (7.0e-5 at 45k, 8.6e-5 at
119k, 1.2e-4 at 272k unknowns: a 25 x 50 x 6 mm box, 4 layers)."""
ELASTIC_SOLVE_SECONDS_PER_DOF = 1.9e-6
"""CPU s per body unknown of one coupling solve (right-hand side, back-substitution; 1.6e-6
at 45k, 1.9e-6 at 119k, 2.1e-6 at 272k)."""
COUPLING_ITERATIONS_PER_STEP = 10
"""Film-body iterations per step (Block1: 937 over 103 steps)."""
NEWTON_PER_COUPLING = 2
"""Film Newton iterations per coupling iteration (Block1: 1,866 over 937)."""
TABLE_SOLVES = 40
"""Resistance solves of a reduced table with resolved channels at table_tolerance 1e-3
(grooves3: 39)."""
START_SECONDS = 2.0
"""Python with dolfinx/PETSc/MPI, gmsh and matplotlib imported, and the scene read (pint), s
(Block1's reduced run: 3.2-4.5 s of CPU in all, 0.17 s of it set-up and solve; 1.0 before
left the plan at 0.48-0.54 of the measured CPU time on a loaded machine)."""
SPECTRAL_CLOSURE_SECONDS = 0.35
"""Persson contact and Bruggeman flow-factor tables of a spectral surface (disk cache), s."""
JIT_SECONDS = {"cold": 2.7, "warm": 0.05}
"""Form compilation with an empty / a filled dolfinx cache, s."""
OUTPUT_SECONDS = 0.8
"""summary.json and the PNG plots of a run, s."""


def _forms_cached() -> bool:
    """Whether dolfinx's form cache (``$XDG_CACHE_HOME/fenics``) holds compiled forms."""
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "fenics"
    try:
        return any(root.iterdir())
    except OSError:
        return False


def estimate(scene, effects: dict, elements: int) -> dict:
    """Dofs and seconds the run will take (a model; see the module docstring)."""
    from .geometry.cache import is_cached
    from .geometry.kinds import resolves_channels
    from .solvers.options import linear_defaults

    degree = scene.numerics.element_degree
    vertices = elements / 2
    dofs = int(vertices * (1 if degree == 1 else 4))
    resolved = resolves_channels(scene.geometry)
    decades = math.log10(scene.time.end / scene.time.start)
    if effects["method"]["choice"] == "reduced":
        solver = linear_defaults(scene.numerics.linear_solver, dofs, 1.0)[0]
        solves = min(scene.numerics.table_points, TABLE_SOLVES) if resolved else 1
        fields = 1
    else:
        solver = "direct"
        layer = effects["block"]["choice"] in ("compliant", "elastic")
        steps = (LAYER_STEPS_PER_DECADE if layer else STEPS_PER_DECADE) * decades
        if effects.get("sliding", {}).get("choice", "none") != "none":
            steps += estimated_steps(scene)[1]
        fields = 2 if layer else 1
        solves = int(steps * NEWTON_PER_STEP)
    body = {"body_dofs": 0, "coupling_solves": 0, "body_seconds": 0.0, "body_mesh_seconds": 0.0}
    if effects["block"]["choice"] == "elastic":  # a film solve per coupling iteration
        body = elastic_body_cost(elements, steps)
        solves = body["coupling_solves"] * NEWTON_PER_COUPLING
    per_solve = SECONDS_PER_DOF[solver] * dofs * fields ** 1.5 + \
        (SECONDS_PER_SOLVE if effects["method"]["choice"] != "reduced" else 0.0)
    solving = solves * per_solve + body["body_seconds"]
    from .physics.closures import SPECTRAL_MODELS

    cached = scene.geometry.mesh_file is not None or is_cached(scene.geometry, scene.numerics)
    mesh = (CACHED_MESH_SECONDS_PER_ELEMENT if cached else MESH_SECONDS_PER_ELEMENT) * elements
    setup = START_SECONDS + JIT_SECONDS["warm" if _forms_cached() else "cold"] + \
        (SPECTRAL_CLOSURE_SECONDS if scene.surface.model in SPECTRAL_MODELS else 0.0) + mesh + \
        body["body_mesh_seconds"]
    return {"elements": elements, "dofs": dofs * fields + 1, "linear_solves": solves,
            "linear_solver": solver, "mesh_cached": cached, **body,
            "setup_seconds": setup, "solve_seconds": solving, "output_seconds": OUTPUT_SECONDS,
            "estimated_seconds": setup + solving + OUTPUT_SECONDS}


def elastic_body_cost(elements: int, steps: float) -> dict:
    """The elastic block's 3D body: its unknowns (the film's ``elements`` triangles extruded),
    the coupling's solves over ``steps`` time steps and their CPU seconds (factorization and
    back-substitutions; its meshing, a part of the set-up)."""
    dofs = int(ELASTIC_DOFS_PER_TRIANGLE * elements)
    solves = int(steps * COUPLING_ITERATIONS_PER_STEP)
    return {"body_dofs": dofs, "coupling_solves": solves,
            "body_seconds": dofs * (ELASTIC_FACTOR_SECONDS_PER_DOF
                                    + solves * ELASTIC_SOLVE_SECONDS_PER_DOF),
            "body_mesh_seconds": ELASTIC_MESH_SECONDS_PER_TRIANGLE * elements}


def block_rule(numbers: dict) -> str | None:
    """The block rule's numbers in words (``effects.block_effect``), or None without them."""
    from .effects import DEFLECTION_OVER_FILM, FRICTION_MOMENT_RATIO, WINKLER_ASPECT

    if "confined_width_over_thickness" not in numbers:
        return None
    return (f"deflection p0 h0 / E_eff = {numbers['deflection_over_film']:.3g} x the final film "
            f"(compliant above {DEFLECTION_OVER_FILM:g}); confined width sqrt(12 <psi>) / h0 = "
            f"{numbers['confined_width_over_thickness']:.3g} (Winkler not enough at or below "
            f"{WINKLER_ASPECT:g}); friction moment F_x h0 / (F_N L) = "
            f"{numbers['friction_moment_ratio']:.3g} (not enough above "
            f"{FRICTION_MOMENT_RATIO:g})")


def plan_command(scene) -> dict:
    """Print the plan of ``scene`` and return it."""
    from .geometry import estimate_elements
    from .problem import resolve

    problem = resolve(scene)
    scene, effects = problem.scene, problem.effects
    elements = estimate_elements(scene.geometry, scene.numerics)
    cost = estimate(scene, effects, elements)
    g = scene.geometry
    print(f"scene: {scene.source}")
    print(f"geometry: {g.kind}, {len(g.levels)} channel level(s): "
          + (", ".join(f"L{i} {lv.treatment}" for i, lv in enumerate(g.levels, 1)) or "-"))
    print("effects:")
    for name, e in effects.items():
        print(f"  {name:<12} {e['choice']:<11} {e['reason']}")
    rule = block_rule(effects["block"].get("numbers", {}))
    if rule:
        print(f"block rule: {rule}")
    print(f"mesh: ~{cost['elements']:,} triangles, ~{cost['dofs']:,} unknowns "
          f"(P{scene.numerics.element_degree}){', cached' if cost['mesh_cached'] else ''}")
    squeeze, slide = estimated_steps(scene)
    print(f"time steps: ~{squeeze + slide:,.0f} ({STEPS_PER_DECADE} per decade of time, "
          f"{STEPS_PER_SLIDING_LENGTH} per block length slid), within numerics.step_budget "
          f"{scene.numerics.step_budget:,}")
    if cost["body_dofs"]:
        print(f"3D body: ~{cost['body_dofs']:,} unknowns (P2-P1, extruded), one MUMPS "
              f"factorization and ~{cost['coupling_solves']:,} coupling solves, "
              f"{cost['body_seconds']:.3g} s of the solves, meshing "
              f"{cost['body_mesh_seconds']:.3g} s of the set-up")
    print(f"cost: ~{cost['linear_solves']} linear solves ({cost['linear_solver']}), estimated "
          f"{cost['estimated_seconds']:.3g} s: set-up {cost['setup_seconds']:.3g} s (start, "
          f"closures, compilation, meshing), solves {cost['solve_seconds']:.3g} s, output "
          f"{cost['output_seconds']:.3g} s (CPU s, a model: see treadsim/plan.py)")
    return {"effects": effects, **cost}
