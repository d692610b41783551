"""Entry point of a compaction run: scene (+ packing) -> history, snapshots, summary.

:func:`run_scene` loads the scene's packing and calls :func:`run_compaction`, which builds the
model, picks the stepper by ``[solver] kind`` (:class:`~mpfem.compaction.implicit.ImplicitStepper`
or :class:`~mpfem.compaction.explicit.ExplicitStepper`), records the start (row and snapshot),
lets the loading driver (:mod:`mpfem.compaction.driver`) step it to the end (or continue a
checkpoint given as ``resume``) and returns the summary it also hands to ``recorder.finish``.
:func:`run_model` runs a model built without a scene (the 3D brick of
:func:`mpfem.compaction.model.solid_model`) the same way.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict

import numpy as np
from threadpoolctl import threadpool_limits

import packings
from mpfem.compaction.bookkeeping import CompactionError, RunLog
from mpfem.compaction.die_contact import evaluate_contacts
from mpfem.compaction.driver import drive, record_start
from mpfem.compaction.explicit import ExplicitStepper
from mpfem.compaction.implicit import ImplicitStepper
from mpfem.compaction.loading import LoadingProgram
from mpfem.compaction.measures import von_mises
from mpfem.compaction.model import CompactionModel, build_model
from mpfem.compaction.state import SolverState
from mpfem.progress import ProgressSink
from mpfem.results.files import ResumeError
from mpfem.results.recorder import Recorder
from mpfem.scene import Scene
from mpfem.scene.solver import ExplicitOptions, ImplicitOptions


def run_scene(
    scene: Scene,
    recorder: Recorder,
    resume: dict | None = None,
    progress: ProgressSink | Callable[[str], None] | None = print,
) -> dict:
    """Run the compaction a scene describes.

    Parameters
    ----------
    scene : Scene
        Parsed scene (:func:`mpfem.scene.load_scene`); its packing file is read here.
    recorder : Recorder
        Receives history rows, snapshots, checkpoints and the summary.
    resume : dict, optional
        A state previously given to ``recorder.checkpoint``: the run continues from it and
        records the same rows a run left alone would have recorded after it.
    progress : ProgressSink, callable or None
        Receives the recorded rows and warnings (:mod:`mpfem.progress`); a callable taking one
        line gets a status line every few seconds; None for silence.

    Returns
    -------
    dict
        The summary (see :func:`run_compaction`).
    """
    return run_compaction(scene, packings.load(scene.packing_file), recorder, resume, progress)


def run_compaction(
    scene: Scene,
    packing: packings.Packing,
    recorder: Recorder,
    resume: dict | None = None,
    progress: ProgressSink | Callable[[str], None] | None = print,
) -> dict:
    """Run the compaction of ``packing`` under ``scene`` (its packing file is not read).

    Returns the summary: ``status`` ("completed", "max_steps" or "failed"), ``final`` and
    ``peak`` values, ``springback``, ``energies``, ``statistics`` (wall time, steps,
    iterations, cutbacks, largest penetration), ``warnings`` and model sizes. A failed run
    (CompactionError) hands its summary to the recorder, then re-raises.
    """
    options = scene.solver.options
    model = build_model(scene, packing)
    program = LoadingProgram.from_scene(
        scene, model.initial_height, model.solid_area, model.width, model.nominal_speed
    )
    output = scene.output
    log = RunLog(
        model,
        recorder,
        progress,
        output.record_every,
        output.fields_every,
        output.checkpoint_every,
        program=program,
    )
    stepper = make_stepper(model, options)
    if resume is not None:
        try:
            state = SolverState.from_checkpoint(resume)
            log.restore(resume)
        except KeyError as missing:
            raise ResumeError(
                f"the checkpoint lacks {missing}: it was written by another solver kind or "
                "mpfem version, or is damaged; start the run again"
            ) from None
        if state.nodes.shape != model.mesh.nodes.shape:
            raise ResumeError(
                f"the checkpoint holds {state.nodes.shape[0]} nodes, the scene's model "
                f"{model.mesh.n_nodes}: it belongs to another scene or mesh"
            )
    else:
        state = fresh_start(stepper, log)
    try:
        state, status = _drive(stepper, program, log, state)
    except CompactionError as error:
        summary = _summary(scene, model, state, log, "failed", stepper)
        summary["error"] = str(error)
        recorder.finish(summary)
        raise
    summary = _summary(scene, model, state, log, status, stepper)
    recorder.finish(summary)
    return summary


def make_stepper(
    model: CompactionModel, options: ImplicitOptions | ExplicitOptions
) -> ImplicitStepper | ExplicitStepper:
    """The stepper of ``options`` (ExplicitOptions: central differences, else Newton
    increments) for ``model``."""
    if isinstance(options, ExplicitOptions):
        return ExplicitStepper(model, options)
    return ImplicitStepper(model, options)


def fresh_start(stepper: ImplicitStepper | ExplicitStepper, log: RunLog) -> SolverState:
    """The stepper's virgin state, its first row and "start" snapshot recorded (the contacts
    evaluated with the punch at rest at the initial height)."""
    model = log.model
    state = stepper.initial_state()
    at_rest = evaluate_contacts(
        model, state.nodes, state.nodes, model.initial_height, state.contacts, 1.0, False
    )
    record_start(log, state, at_rest)
    return state


def run_model(
    model: CompactionModel,
    program: LoadingProgram,
    options: ImplicitOptions | ExplicitOptions,
    recorder: Recorder,
    record_every: int = 1,
    fields_every: int = 1,
    checkpoint_every: float = math.inf,
    progress: ProgressSink | Callable[[str], None] | None = None,
) -> tuple[SolverState, str, RunLog]:
    """Run a model built without a scene (a 3D body of :func:`mpfem.compaction.model.
    solid_model`, say) through the loading driver, as :func:`run_compaction` runs a scene's:
    the stepper of ``options``, the start recorded, then :func:`mpfem.compaction.driver.drive`.

    ``record_every`` (rows every so many steps, times the stepper's stride), ``fields_every``
    (a snapshot every so many rows) and ``checkpoint_every`` (s of wall time) are those of a
    scene's [output]. Returns the final state, "completed" or "max_steps", and the run log
    (statistics, warnings). A failed step raises CompactionError (a checkpoint first).
    """
    log = RunLog(
        model, recorder, progress, record_every, fields_every, checkpoint_every, program=program
    )
    stepper = make_stepper(model, options)
    state = fresh_start(stepper, log)
    state, status = _drive(stepper, program, log, state)
    return state, status, log


def _drive(stepper, program: LoadingProgram, log: RunLog, state: SolverState):
    """:func:`mpfem.compaction.driver.drive` with the BLAS on one thread. SciPy's SuperLU calls
    small BLAS kernels, whose threads (OpenBLAS: one per core) only compete with numba's
    parallel loops for the cores: on the 65-disc random Cu packing at fineness 12
    (benchmarks/bench_threads.py, 2 cores) 12 implicit increments took 18.22 s on one numba
    thread and 19.36 s on two with the BLAS threaded, 15.61 s and 14.28 s with one BLAS thread;
    3000 explicit steps 12.10 / 8.45 s against 10.33 / 6.70 s."""
    with threadpool_limits(limits=1, user_api="blas"):
        return drive(stepper, program, log, state)


def _number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _finite_numbers(value):
    """``value`` (nested dicts and lists) with every NaN or infinity replaced by None: a failed
    run's state may hold them, and JSON has no spelling for them (it writes null)."""
    if isinstance(value, dict):
        return {key: _finite_numbers(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_finite_numbers(item) for item in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _summary(scene, model, state: SolverState, log: RunLog, status: str, stepper) -> dict:
    height = model.initial_height - state.travel
    energy = state.energy
    compact = float(np.ptp(state.nodes[:, -1]))
    peak_compact = log.stats.peak_compact_height
    stabilisation = energy.numerical / energy.internal if energy.internal > 0.0 else 0.0
    extras = stepper.summary(state, log)  # before the warnings are read: it may warn
    vm = von_mises(state.stress)
    unloaded = status == "completed" and scene.loading.unload and math.isfinite(peak_compact)
    summary = {
        "status": status,
        "solver": scene.solver.kind,
        "options": asdict(scene.solver.options),
        "model": {
            "particles": int(model.mesh.n_bodies),
            "nodes": int(model.mesh.n_nodes),
            "elements": int(model.mesh.n_elements),
            "solid_area_mm2": model.solid_area,
            "disc_area_mm2": model.disc_area,
            "initial_relative_density": (
                model.solid_area / (model.punch_area * model.initial_height)
            ),
            "die_width_mm": model.width,
            "initial_height_mm": model.initial_height,
        },
        "final": {
            "step": state.step,
            "time_s": state.time,
            "stage": state.stage,
            "punch_displacement_mm": state.travel,
            "relative_density": model.solid_area / (model.punch_area * height),
            "punch_pressure_MPa": state.top_force / model.punch_area,
            "compact_height_mm": compact,
            "max_von_mises_MPa": float(vm.max()),
            "mean_von_mises_MPa": float(vm.mean()),
            "max_equivalent_plastic_strain": float(state.plastic_strain.max()),
        },
        "peak": {
            "punch_pressure_MPa": log.stats.peak_pressure,
            "relative_density": log.stats.peak_density,
            "step": log.stats.peak_step,
            "compact_height_mm": _number(peak_compact),
        },
        "springback": {
            "height_recovered_mm": compact - peak_compact if unloaded else None,
            "relative": (compact - peak_compact) / peak_compact if unloaded else None,
        },
        "energies": {
            "internal": energy.internal,
            "external_work": energy.external,
            "kinetic": energy.kinetic,
            "penalty": energy.penalty,
            "friction_dissipation": energy.friction,
            "numerical_dissipation": energy.numerical,
            "numerical_to_internal": stabilisation,
            "balance_error": energy.balance_error,
        },
        "statistics": log.statistics(),
        "warnings": list(log.warnings),
    }
    for section, entries in extras.items():
        summary[section].update(entries)
    return _finite_numbers(summary)
