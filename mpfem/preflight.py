"""Checks of a run before anything is written: the whole scene and packing, and its cost.

:func:`preflight` is called by ``mpfem run`` (and the sweeps) after the scene and packing are
loaded and before an output folder is created or replaced. It raises
:class:`mpfem.scene.SceneError` naming the problem and what to change; otherwise it returns the
lines of the run's plan to print before the first step.

In order, each before anything bigger is built:

1. solver options and material labels;
2. the mesh sizes by arithmetic on the particles' unit meshes (:func:`mpfem.plan.mesh_sizes`)
   and the memory estimate from them (:func:`mpfem.plan.memory_bytes`, measured constants):
   a run whose estimate exceeds the memory available (``MemAvailable`` of /proc/meminfo, else
   the free physical pages) is refused, naming both and ``--force``;
3. the plan (:func:`mpfem.plan.plan_scene`; explicit: the model is built for its stable step):
   a run whose estimated wall time exceeds :data:`WALL_TIME_LIMIT` is refused with its step
   count, wall time and (explicit) stable step, unless forced; an explicit quasi-static run
   whose kinetic estimate exceeds the solver's limit is refused (the solver would refuse it
   too; ``[solver] quasi_static = false`` makes it a dynamic run).
"""

from __future__ import annotations

import os

import packings
from mpfem import plan
from mpfem.compaction.model import EXPLICIT_PUNCH_SPEED, nominal_speed
from mpfem.compaction.quasi_static import QUASI_STATIC_ESTIMATE_LIMIT
from mpfem.mesh.disc import MeshParameterError
from mpfem.scene import Scene, SceneError
from mpfem.scene.solver import ExplicitOptions
from mpfem.solver.explicit import TimeStepError

# Longest estimated wall time (s) a run may have without --force: one day. It is above every
# run the studies plan at full size (honeycomb 80 of cu_packings_2d: 14.5 h; ti64_hvc_2d: up to
# 5.4 h per friction) even with the planner's spread (wall times varied by up to 2.5x with the
# machine's load), and far below what broken settings give (time_step = 1e-300: 1e290 h; the
# old explicit default of 10 mm/s on 2 x 2 Cu discs: 584,000 steps in 24 min reached rho 0.787
# of 0.97). Longer runs are possible (checkpoints make any run resumable): plan them with
# `mpfem plan` and run with --force.
WALL_TIME_LIMIT = 24.0 * 3600.0


def available_memory() -> float | None:
    """Memory available to a new run, bytes: MemAvailable of /proc/meminfo (Linux), else the
    free physical pages (os.sysconf), else None."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


def preflight(scene: Scene, packing: packings.Packing, *, force: bool = False) -> list[str]:
    """Validate ``scene`` on ``packing`` and estimate its cost without running or writing.

    Parameters
    ----------
    scene : Scene
        The parsed scene.
    packing : packings.Packing
        Its loaded packing.
    force : bool
        Run even where the estimate of memory or wall time says the run will not fit.

    Returns
    -------
    list of str
        The lines of the run's plan (particles, elements, nodes and DOFs, steps or increments,
        wall time and memory, all estimates) to print before the first step.

    Raises
    ------
    SceneError
        Solver options, material labels, sizes, wall time or a quasi-static claim that the run
        would refuse or not survive.
    """
    options = scene.solver.options
    missing = sorted({str(m) for m in packing.material} - set(scene.materials))
    if missing:
        raise SceneError(
            f"the packing uses material(s) {', '.join(map(repr, missing))} that [materials] "
            f"does not define (defined: {', '.join(sorted(scene.materials))})"
        )
    if packing.dim != 2:
        raise SceneError("only 2D packings can be compacted so far")
    try:
        sizes = plan.mesh_sizes(scene, packing)
    except MeshParameterError as error:
        raise SceneError(f"[mesh] {error}") from None
    memory = plan.memory_bytes(scene.solver.kind, sizes.n_elements)
    available = available_memory()
    if available is not None and memory > available and not force:
        raise SceneError(
            f"the run would need about {_bytes(memory)} of memory ({sizes.n_elements} elements "
            f"of {len(sizes.elements)} particles; estimate), and {_bytes(available)} is "
            "available: use fewer particles, a coarser [mesh] fineness or a symmetry cell, or "
            "--force to run anyway"
        )
    try:
        result = plan.plan_scene(scene, packing)
    except MeshParameterError as error:
        raise SceneError(f"[mesh] {error}") from None
    except TimeStepError as error:  # a fixed time_step above the stable one, unforced
        raise SceneError(f"[solver] {error}") from None
    if isinstance(options, ExplicitOptions) and options.quasi_static:
        _check_quasi_static(result)
    if result.wall_time > WALL_TIME_LIMIT and not force:
        raise SceneError(_too_long(result, options))
    return plan_lines(result, available)


def _check_quasi_static(result: plan.Plan) -> None:
    estimate = result.kinetic_estimate
    if estimate is None or estimate <= QUASI_STATIC_ESTIMATE_LIMIT:
        return
    speed = nominal_speed(result.scene)
    raise SceneError(
        f"not quasi-static: the compact's scaled mass moving at the punch speed {speed:g} mm/s "
        f"would carry {estimate:.3g} of the work of compaction (estimate; at most "
        f"{QUASI_STATIC_ESTIMATE_LIMIT:g}): lower mass_scaling / target_time_step or the punch "
        f"speed to at most {speed * (QUASI_STATIC_ESTIMATE_LIMIT / estimate) ** 0.5:.3g} mm/s "
        "(or set [solver] quasi_static = false for a dynamic run)"
    )


def _too_long(result: plan.Plan, options) -> str:
    """The refusal of a run whose estimated wall time exceeds WALL_TIME_LIMIT."""
    scene = result.scene
    limit = _duration(WALL_TIME_LIMIT)
    if result.time_step is None:
        return (
            f"the run would take about {result.expected_steps:.3g} implicit increments, wall time "
            f"about {_duration(result.wall_time)} (estimate, mpfem plan; limit {limit}): raise "
            "[solver] initial_increment / max_increment, coarsen the mesh, or --force"
        )
    what = (
        f"the run would take about {result.expected_steps:.3g} explicit steps of "
        f"{result.time_step:.4g} s (stable step {result.stable_step:.4e} s), wall time about "
        f"{_duration(result.wall_time)} (estimate, mpfem plan; limit {limit})"
    )
    if options.time_step > 0.0 and options.time_step < options.safety_factor * result.stable_step:
        return (
            f"{what}: [solver] time_step {options.time_step:.4g} s is "
            f"{options.time_step / result.stable_step:.3g} of the stable step; raise it (0: "
            f"{options.safety_factor:g} x the stable step), or --force"
        )
    speed = nominal_speed(scene)
    fits = speed * result.wall_time / WALL_TIME_LIMIT
    hint = f"a punch speed of at least {fits:.3g} mm/s fits the limit"
    if scene.loading.punch_speed is not None and speed < EXPLICIT_PUNCH_SPEED <= fits:
        hint += f" (the explicit default, {EXPLICIT_PUNCH_SPEED:g} mm/s, does not)"
    return f"{what}: {hint}; or coarsen the mesh, or --force"


def plan_lines(result: plan.Plan, available: float | None) -> list[str]:
    """The plan printed before the first step: sizes, steps, wall time and memory."""
    mesh, scene = result.mesh, result.scene
    speed = nominal_speed(scene)
    given = scene.loading.punch_speed is not None or bool(scene.loading.displacement_curve)
    speed_note = "" if given else f" (the {scene.solver.kind} default)"
    if result.time_step is None:
        steps = f"about {result.expected_steps} increments"
    else:
        steps = (
            f"about {result.expected_steps} steps of {result.time_step:.3g} s (stable "
            f"{result.stable_step:.3g} s)"
        )
    room = f" of {_bytes(available)} available" if available is not None else ""
    wall = f"about {_duration(result.wall_time)}"
    if result.wall_time_upper is not None:  # increments above the calibration's cut back
        wall += f", up to {_duration(result.wall_time_upper)} with cutbacks"
    return [
        f"plan: {len(mesh.elements)} particles, {mesh.n_elements} elements, {mesh.n_nodes} "
        f"nodes, {mesh.n_dofs} DOFs; punch travel {result.travel:.4g} mm at {speed:g} mm/s"
        f"{speed_note}",
        f"  {scene.solver.kind}: {steps}, wall time {wall} (loading and hold, no start-up or "
        f"release), memory about {_bytes(result.memory)}{room} (estimates: mpfem plan)",
    ]


def _bytes(value: float) -> str:
    if value >= 1e9:
        return f"{value / 1e9:.1f} GB"
    return f"{value / 1e6:.0f} MB"


def _duration(seconds: float) -> str:
    if seconds < 120.0:
        return f"{seconds:.0f} s"
    if seconds < 7200.0:
        return f"{seconds / 60.0:.0f} min"
    if seconds < 1e6 * 3600.0:
        return f"{seconds / 3600.0:.1f} h"
    return f"{seconds / 3600.0:.3g} h"
