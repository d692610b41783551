"""Entry point of a compaction run: scene (+ packing) -> history, snapshots, summary.

:func:`run_scene` loads the scene's packing and calls :func:`run_compaction`, which builds the
model, picks the solver by ``[solver] kind``, records the start (row and snapshot), steps to the
end (or continues a checkpoint given as ``resume``) and returns the summary it also hands to
``recorder.finish``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict

import numpy as np

import packings
from mpfem.compaction.bookkeeping import CompactionError, RunLog
from mpfem.compaction.explicit import ExplicitSetup, initial_explicit_state, run_explicit
from mpfem.compaction.implicit import initial_implicit_state, run_implicit
from mpfem.compaction.loading import LoadingProgram
from mpfem.compaction.measures import element_fields, von_mises
from mpfem.compaction.model import CompactionModel, build_model, evaluate_contacts
from mpfem.compaction.state import SolverState
from mpfem.progress import ProgressSink
from mpfem.results.files import ResumeError
from mpfem.results.recorder import Recorder
from mpfem.scene import Scene
from mpfem.scene.solver import ExplicitOptions

# stabilisation (implicit) energy above this fraction of the internal energy is warned about
STABILISATION_WARNING = 0.01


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
    explicit = isinstance(options, ExplicitOptions)
    setup = ExplicitSetup(model, options) if explicit else None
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
        if explicit:
            state = initial_explicit_state(model, options)
        else:
            state = initial_implicit_state(model, options)
        _record_start(model, state, log)
    try:
        if explicit:
            state, status = run_explicit(model, program, options, log, state, setup)
        else:
            state, status = run_implicit(model, program, options, log, state)
    except CompactionError as error:
        summary = _summary(scene, model, state, log, "failed", setup)
        summary["error"] = str(error)
        recorder.finish(summary)
        raise
    if status == "completed":
        log.checkpoint(state.to_checkpoint())
    summary = _summary(scene, model, state, log, status, setup)
    recorder.finish(summary)
    return summary


def _record_start(model: CompactionModel, state: SolverState, log: RunLog) -> None:
    contacts = evaluate_contacts(
        model, state.nodes, state.nodes, model.initial_height, state.contacts, 1.0, False
    )
    log.record(log.row(0, 0.0, state.stage, 0.0, state.nodes, contacts, state.energy, 0, 0.0))
    fields = element_fields(state.stress, state.plastic_strain)
    log.snapshot(0, 0.0, state.nodes, fields, "start", state.contact_force)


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


def _summary(scene, model, state: SolverState, log: RunLog, status: str, setup) -> dict:
    height = model.initial_height - state.travel
    energy = state.energy
    compact = float(np.ptp(state.nodes[:, 1]))
    peak_compact = log.stats.peak_compact_height
    stabilisation = energy.numerical / energy.internal if energy.internal > 0.0 else 0.0
    if not isinstance(setup, ExplicitSetup) and stabilisation > STABILISATION_WARNING:
        log.warn(
            f"stabilisation energy is {stabilisation:.2%} of the internal energy (above "
            f"{STABILISATION_WARNING:.0%}): lower [solver] stabilisation"
        )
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
            "initial_relative_density": model.solid_area / (model.width * model.initial_height),
            "die_width_mm": model.width,
            "initial_height_mm": model.initial_height,
        },
        "final": {
            "step": state.step,
            "time_s": state.time,
            "stage": state.stage,
            "punch_displacement_mm": state.travel,
            "relative_density": model.solid_area / (model.width * height),
            "punch_pressure_MPa": state.top_force / model.width,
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
    if isinstance(setup, ExplicitSetup):
        summary["statistics"]["time_step_s"] = state.time_step
        summary["statistics"]["added_mass_fraction"] = setup.added_mass_fraction
        hourglass = float(state.hourglass_work.sum())
        summary["energies"]["hourglass"] = hourglass
        summary["energies"]["hourglass_to_internal"] = (
            hourglass / energy.internal if energy.internal > 0.0 else 0.0
        )
        limit = scene.solver.options.kinetic_ratio_limit
        summary["statistics"]["quasi_static"] = log.stats.max_kinetic_ratio <= limit
    return _finite_numbers(summary)
