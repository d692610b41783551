"""Implicit quasi-static compaction: punch-displacement increments with adaptive size.

Each increment moves the top punch (by the loading program) and solves equilibrium by
Newton–Raphson with the consistent tangent and line search (:mod:`mpfem.compaction.increment`).
Increment control (MSC Marc style): an increment converged in at most ``easy_iterations`` grows
the next one by ``growth`` (up to ``max_increment``); a failed one (no convergence, inverted
element) is retried at ``cutback`` times the size; after ``max_cutbacks`` consecutive failures
or below ``min_increment`` the run writes a checkpoint and stops with a CompactionError saying
what to change; a singular tangent (a particle that nothing holds, without stabilisation) stops
it at once, as no increment size cures it. The predictor is the last increment's displacement
scaled to the new size.
"""

from __future__ import annotations

import numpy as np

from mpfem.assembly import sparsity_pattern
from mpfem.compaction.bookkeeping import CompactionError, RunLog
from mpfem.compaction.increment import (
    SingularTangentError,
    solve_increment,
    stabilisation_stiffness,
)
from mpfem.compaction.loading import DONE, HOLD, LOAD, RELEASE, LoadingProgram
from mpfem.compaction.measures import element_fields
from mpfem.compaction.model import CompactionModel, evaluate_contacts
from mpfem.compaction.state import SolverState
from mpfem.contact import ContactParameterError
from mpfem.element import ElementInversionError, QuadState
from mpfem.scene.solver import ImplicitOptions
from mpfem.solver.static import NewtonConvergenceError

# a stage remainder below this fraction of an increment is merged into it
MERGE_FRACTION = 0.01


def initial_implicit_state(model: CompactionModel, options: ImplicitOptions) -> SolverState:
    """Virgin state at t = 0: undeformed mesh, no stress, no contact history."""
    m = model.mesh.n_elements
    quad = QuadState.initial(m)
    initial, _, _ = options.increments(model.initial_height)
    return SolverState.at_rest(
        model.mesh.nodes,
        model.boundary.n_segments,
        (quad.elastic_left_cauchy_green, quad.equivalent_plastic_strain),
        np.zeros((m, 4, 4)),
        time_step=initial / model.nominal_speed,
    )


def _plan(state: SolverState, program: LoadingProgram, release_dt: float):
    """(dt, new punch travel, whether the increment ends its stage by time) of the next try."""
    if state.stage == LOAD:
        remaining = program.load_end_time() - state.time
        dt = state.time_step
        ends = remaining <= dt * (1.0 + MERGE_FRACTION)
        dt = remaining if ends else dt
        return dt, program.load_displacement(state.time + dt), ends
    if state.stage == HOLD:
        remaining = state.stage_start + program.hold_time - state.time
        dt = state.time_step
        ends = remaining <= dt * (1.0 + MERGE_FRACTION)
        return (remaining if ends else dt), state.peak_travel, ends
    dt = min(state.time_step, release_dt)
    travel = state.peak_travel - program.speed * (state.time + dt - state.stage_start)
    return dt, travel, False


def _affine_predictor(model: CompactionModel, nodes: np.ndarray, travel: float) -> np.ndarray:
    """u (2 n,) of a uniform vertical compression by the punch travel (mm): the first
    increment's predictor, which has no previous increment to scale."""
    u = np.zeros_like(nodes)
    u[:, 1] = -travel * nodes[:, 1] / model.initial_height
    return u.ravel()


def _failure_message(error: Exception, model: CompactionModel, state: SolverState, dt, speed):
    cause = error.__cause__ if isinstance(error.__cause__, ElementInversionError) else error
    where = ""
    if isinstance(cause, ElementInversionError):
        body = int(model.mesh.element_body[cause.element])
        where = f" (element {cause.element} of particle {body} inverted)"
    return (
        f"implicit increment {state.step + 1} in stage {state.stage!r} at punch travel "
        f"{state.travel:.6g} mm failed{where}: {error}. Increment {dt * speed:.3e} mm after "
        f"the allowed cutbacks. Try a smaller initial_increment / max_increment, more "
        f"max_iterations, a lower [contact] penalty_factor, a finer mesh, [mesh] rotation = 0 "
        f"on a turned mesh coarser than fineness 12, or a larger stabilisation (it biases the "
        f"pressure: 1e-4 raised it by 3-20% on a 16-disc Cu compact)"
    )


def _singular_message(model: CompactionModel, state: SolverState, height: float, beta: float):
    """The error of a singular tangent, naming the particles that touch nothing at the start of
    the increment (their rigid-body motion is what nothing holds)."""
    contacts = evaluate_contacts(model, state.nodes, state.nodes, height, state.contacts, 1.0, True)
    touched = np.unique(contacts.rows[contacts.values != 0.0] // 2)
    free = np.setdiff1d(np.arange(model.mesh.n_bodies), model.mesh.node_body[touched])
    if free.size:
        what = f"particle(s) {', '.join(map(str, free))}, which touch nothing"
    else:
        what = "a particle (turning about a single contact, say)"
    remedy = "set [solver] stabilisation > 0 (default 1e-6)" if beta == 0.0 else "raise it"
    return (
        f"implicit increment {state.step + 1} in stage {state.stage!r} at punch travel "
        f"{state.travel:.6g} mm: singular tangent, nothing holds the rigid-body motion of "
        f"{what} (stabilisation = {beta:g}); {remedy}"
    )


def _commit(state: SolverState, inc, dt: float, travel: float, height: float) -> None:
    """Advance the state by a converged increment (energies included)."""
    dx = inc.nodes - state.nodes
    state.energy.advance(
        dx,
        (state.internal_force, inc.internal_force),
        (state.contact_force, inc.contacts.force),
        (state.top_force, inc.contacts.top_force),
        travel - state.travel,
        inc.stabilisation_work,
        0.0,
        inc.contacts.penalty_energy,
    )
    state.previous_increment = dx
    state.previous_time_step = dt
    state.nodes = inc.nodes
    quad = inc.elements
    state.elastic_left_cauchy_green = quad.state.elastic_left_cauchy_green
    state.plastic_strain = quad.state.equivalent_plastic_strain
    state.stress = quad.stress
    state.internal_force = inc.internal_force
    state.contact_force = inc.contacts.force
    state.top_force = inc.contacts.top_force
    state.contacts = inc.contact_states
    state.time += dt
    state.travel = travel
    state.step += 1


def run_implicit(
    model: CompactionModel,
    program: LoadingProgram,
    options: ImplicitOptions,
    log: RunLog,
    state: SolverState,
) -> tuple[SolverState, str]:
    """Step the implicit solver from ``state`` to the end of the program.

    Returns the final state and how the run ended: "completed" or "max_steps" (a checkpoint is
    written then). Raises CompactionError after too many cutbacks (a checkpoint first).
    """
    pattern = sparsity_pattern(model.mesh.elements, model.mesh.n_nodes)
    stabilisation = stabilisation_stiffness(model, options.stabilisation)
    initial, largest, smallest = options.increments(model.initial_height)
    speed = program.speed
    release_dt = initial / 4.0 / speed
    consecutive = 0
    steps_here = 0
    while state.stage != DONE:
        if options.max_steps and steps_here >= options.max_steps:
            log.checkpoint(state.to_checkpoint())
            return state, "max_steps"
        dt, travel, ends = _plan(state, program, release_dt)
        height = model.initial_height - travel
        scale = dt / state.previous_time_step if state.previous_time_step > 0.0 else 0.0
        start = (scale * state.previous_increment).ravel()
        if state.step == 0 and state.stage == LOAD:
            start = _affine_predictor(model, state.nodes, travel - state.travel)
        quad_state = QuadState(state.elastic_left_cauchy_green, state.plastic_strain)
        try:
            inc = solve_increment(
                model, state.nodes, quad_state, state.contacts, height, dt, start,
                stabilisation, pattern, options, state.step + 1,
            )  # fmt: skip
        except SingularTangentError as error:
            log.checkpoint(state.to_checkpoint())
            message = _singular_message(model, state, height, options.stabilisation)
            raise CompactionError(message) from error
        except (NewtonConvergenceError, ElementInversionError, ContactParameterError) as error:
            log.stats.cutbacks += 1
            consecutive += 1
            state.time_step = dt * options.cutback
            if consecutive > options.max_cutbacks or state.time_step * speed < smallest:
                log.checkpoint(state.to_checkpoint())
                raise CompactionError(_failure_message(error, model, state, dt, speed)) from error
            continue
        consecutive = 0
        steps_here += 1
        log.stats.iterations += inc.iterations
        log.stats.steps += 1
        _commit(state, inc, dt, travel, height)
        if inc.iterations <= options.easy_iterations and not ends and state.stage != HOLD:
            state.time_step = min(state.time_step * options.growth, largest / speed)
        if inc.contacts.max_penetration_fraction > options.penetration_warning:
            log.warn(
                f"penetration reached {inc.contacts.max_penetration_fraction:.3f} of the element "
                f"size (step {state.step}, above {options.penetration_warning}): raise [contact] "
                "penalty_factor or set augmented_lagrangian = true",
                "penetration",
            )
        stage_before = state.stage
        hold_dt = program.hold_time / max(options.hold_increments, 1)
        _advance_stage(state, program, inc.contacts, ends, initial / speed, hold_dt, log)
        finish_row = state.stage != stage_before
        if finish_row or state.step % log.record_every == 0:
            snapshot_due = log.record(
                _row(log, state, stage_before, inc.contacts, inc.iterations, dt)
            )
            fields = element_fields(state.stress, state.plastic_strain)
            if stage_before == LOAD and state.stage != LOAD:
                log.snapshot(
                    state.step, state.time, state.nodes, fields, "peak load", state.contact_force
                )
            elif state.stage == DONE:
                log.snapshot(
                    state.step, state.time, state.nodes, fields, "end", state.contact_force
                )
            elif snapshot_due:
                log.snapshot(
                    state.step, state.time, state.nodes, fields, "periodic", state.contact_force
                )
            if log.checkpoint_due():
                log.checkpoint(state.to_checkpoint())
    return state, "completed"


def _row(log: RunLog, state: SolverState, stage: str, contacts, iterations: int, dt) -> dict:
    return log.row(
        state.step, state.time, stage, state.travel, state.nodes, contacts, state.energy,
        iterations, dt,
    )  # fmt: skip


def _advance_stage(state, program, contacts, ends, initial_dt, hold_dt, log) -> None:
    """Move to the next stage when this one is over."""
    over = ends
    if state.stage == LOAD:
        over = ends or contacts.top_force / log.model.width >= program.target_pressure
    elif state.stage == RELEASE:
        over = contacts.top_force <= 0.0
        if not over and state.travel <= 0.0:
            log.warn("the punch went back to its initial position before the force vanished")
            over = True
    if not over:
        return
    if state.stage == LOAD:
        state.peak_travel = state.travel
        log.stats.peak_compact_height = float(state.nodes[:, 1].max() - state.nodes[:, 1].min())
    state.stage = program.next_stage(state.stage)
    state.stage_start = state.time
    state.previous_increment = np.zeros_like(state.previous_increment)
    state.previous_time_step = 0.0
    state.time_step = hold_dt if state.stage == HOLD else initial_dt
