"""The loading driver: one loop over the stages of a loading program, for any stepper.

The driver owns the loading stages (:mod:`mpfem.compaction.loading`: load, hold, release,
done): when a stage ends, the travel at peak load, the start time of the next stage; and the
bookkeeping around the steps: the history rows (every ``record_every x record_stride`` steps
and at every stage end), the warnings, the field snapshots ("start", "periodic", "peak load",
"end"), the checkpoints (every ``checkpoint_every`` wall-clock seconds at a recorded row, at
``max_steps``, on a failure and at the end) and the ``max_steps`` stop.

A stepper moves the compact by one step (explicit) or increment (implicit) towards the
programmed punch travel and reports the contact forces at its end; it owns everything inside
the step: its size (growth and cutbacks, the stable step), its retries, its own monitors. The
:class:`Stepper` protocol is all the driver knows of it. :class:`~mpfem.compaction.implicit.
ImplicitStepper` (Newton increments) and :class:`~mpfem.compaction.explicit.ExplicitStepper`
(central differences) implement it; a new time integrator (implicit dynamics, say: Newmark
increments with the Newton loop and cutbacks of the implicit stepper inside ``advance`` and the
velocities of the explicit one in the state) is a third class with these methods, not a copy
of this loop.

Where the steppers' stage ends differ, the stepper says so: ``advance`` reports whether its step
reached the end of the stage by time or travel (the implicit stepper merges a remainder below 1%
of an increment into it; the explicit one shortens its last load step to land on the target
travel), ``release_bottom_fraction`` makes the release wait for the bottom punch too (explicit)
and ``stage_changed`` resets what a new stage must not inherit (the implicit predictor).

Dimension: nodes are (n, d) and the punch axis is the last coordinate; the model is read only
through the run log (:class:`mpfem.compaction.bookkeeping.RunLog`: its history row, snapshots
and ``punch_area``, which turns punch forces into pressures).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from mpfem.compaction.bookkeeping import CompactionError, RunLog
from mpfem.compaction.loading import DONE, HOLD, LOAD, RELEASE, LoadingProgram
from mpfem.compaction.measures import element_fields
from mpfem.compaction.state import SolverState


class PunchForces(Protocol):
    """What the driver and the history row read of the contacts at the end of a step (N/mm in
    2D, N in 3D; >= 0 in compression)."""

    top_force: float  # of the compact on the moving punch
    bottom_force: float  # on the fixed punch
    wall_force: float  # mean normal force on the die walls
    wall_friction_force: float  # punch-axis force of the compact on the walls
    max_penetration_fraction: float  # largest penetration / local element size


@dataclass(frozen=True)
class Stage:
    """The loading stage a step is taken in.

    Attributes
    ----------
    name : "load", "hold" or "release".
    start : time the stage began, s.
    end_time : time the stage ends by the program, s (the end of the loading curve or the
        target travel; the end of the hold; inf for the release, which ends on force).
    target_travel : punch travel that ends the loading, mm (inf outside the loading).
    peak_travel : punch travel at the end of the loading, mm (0 before it ends).
    program : the loading program.
    """

    name: str
    start: float
    end_time: float
    target_travel: float
    peak_travel: float
    program: LoadingProgram

    @classmethod
    def of(cls, state: SolverState, program: LoadingProgram) -> Stage:
        """The stage ``state`` is in under ``program``."""
        if state.stage == LOAD:
            end, target = program.load_end_time(), program.target_displacement
        elif state.stage == HOLD:
            end, target = state.stage_start + program.hold_time, np.inf
        else:
            end, target = np.inf, np.inf
        return cls(state.stage, state.stage_start, end, target, state.peak_travel, program)

    def travel(self, time: float) -> float:
        """Programmed punch travel (mm, towards the compact) at ``time`` (s) in this stage."""
        return self.program.punch_displacement(self.name, time, self.start, self.peak_travel)

    def reached(self, time: float, travel: float) -> bool:
        """Whether a step ending at ``time`` (s) with the punch at ``travel`` (mm) has reached
        the programmed end of the stage (time, or the target travel of the loading)."""
        return travel >= self.target_travel or time >= self.end_time


@dataclass(frozen=True)
class Step:
    """What a stepper reports of a step it took.

    Attributes
    ----------
    contacts : the contact forces at the end of the step.
    reached_end : the step reached the programmed end of its stage (:meth:`Stage.reached`, or
        the stepper's own rule for it).
    iterations : Newton iterations of the step (0 for explicit), added to the statistics and
        written in the history row.
    time_step : the step size the history row reports, s.
    """

    contacts: PunchForces
    reached_end: bool
    iterations: int
    time_step: float


class StepFailure(CompactionError):
    """A step that could not be taken (the message says what to change); ``last_good`` is the
    state to checkpoint (the state before the step: a stepper may have changed ``state``)."""

    def __init__(self, message: str, last_good: SolverState) -> None:
        super().__init__(message)
        self.last_good = last_good


class Stepper(Protocol):
    """A time integrator the driver can run.

    Implemented by ImplicitStepper and ExplicitStepper. A new one (implicit dynamics: Newmark or
    HHT increments) is a class with these attributes and methods: its ``advance`` takes one
    increment to the punch travel ``stage.travel(t + dt)`` (Newton with cutbacks inside, as
    ImplicitStepper does, velocities and accelerations in the state), reports
    ``stage.reached(...)`` or its own landing on the stage end, and the driver does the rest.

    Attributes
    ----------
    max_steps : steps of one call to :func:`drive` before it stops ("max_steps"), 0: no limit.
    record_stride : steps per unit of the scene's ``record_every`` (explicit: 100).
    penetration_warning : largest penetration / element size above which the driver warns.
    penetration_remedy : the advice of that warning.
    release_bottom_fraction : the release ends only once the bottom punch carries at most this
        fraction of the peak punch force (None: once the top punch force vanishes).
    """

    max_steps: int
    record_stride: int
    penetration_warning: float
    penetration_remedy: str
    release_bottom_fraction: float | None

    def initial_state(self) -> SolverState:
        """The virgin state at t = 0 (undeformed, at rest, stage "load")."""
        ...

    def begin(self, state: SolverState, program: LoadingProgram, log: RunLog) -> None:
        """Prepare the steps of one call to :func:`drive` from ``state`` (a fresh start or a
        resumed checkpoint); a CompactionError here stops the run before its first step."""
        ...

    def advance(self, state: SolverState, stage: Stage, log: RunLog) -> Step:
        """Take one step (increment) in ``stage``, with any retries inside, and update
        ``state`` to its end (time, travel, step count, forces, energies). Raises StepFailure
        where no step can be taken."""
        ...

    def stage_changed(self, state: SolverState) -> None:
        """``state`` has just entered the stage ``state.stage`` ("done" included)."""
        ...

    def monitor(self, state: SolverState, log: RunLog) -> None:
        """Before each recorded row: the stepper's own checks (warnings, statistics)."""
        ...

    def stage_done(self, state: SolverState, finished: str, log: RunLog) -> None:
        """After the row of the step that ended stage ``finished``; a CompactionError stops
        the run (the driver checkpoints ``state`` first)."""
        ...

    def summary(self, state: SolverState, log: RunLog) -> dict[str, dict]:
        """Extra summary entries by section ("statistics", "energies"), read before the
        summary's warnings (a stepper may warn here)."""
        ...


def record_start(log: RunLog, state: SolverState, contacts: PunchForces) -> None:
    """Record the first row (step 0) and the "start" snapshot of a fresh run, the contacts
    evaluated in the state's configuration with the punch at rest."""
    log.record(log.row(0, 0.0, state.stage, 0.0, state.nodes, contacts, state.energy, 0, 0.0))
    fields = element_fields(state.stress, state.plastic_strain, log.model.element.gauss_weights)
    log.snapshot(0, 0.0, state.nodes, fields, "start", state.contact_force)


def drive(
    stepper: Stepper, program: LoadingProgram, log: RunLog, state: SolverState
) -> tuple[SolverState, str]:
    """Step ``stepper`` from ``state`` through the stages of ``program`` (see the module doc).

    Returns the final state and "completed" (a checkpoint of the end written) or "max_steps"
    (``stepper.max_steps`` steps taken in this call; checkpoint written). A failed step
    (StepFailure, or a CompactionError of ``stage_done``) is re-raised after a checkpoint of
    the last good state.
    """
    stepper.begin(state, program, log)
    steps_here = 0
    while state.stage != DONE:
        if stepper.max_steps and steps_here >= stepper.max_steps:
            log.checkpoint(state.to_checkpoint())
            return state, "max_steps"
        try:
            step = stepper.advance(state, Stage.of(state, program), log)
        except StepFailure as failure:
            log.checkpoint(failure.last_good.to_checkpoint())
            raise
        steps_here += 1
        log.stats.steps += 1
        log.stats.iterations += step.iterations
        _warn_penetration(stepper, state, step.contacts, log)
        finished = state.stage
        if _stage_over(stepper, state, step, program, log):
            _next_stage(stepper, state, program, log)
        ended = state.stage != finished
        if not ended and state.step % (log.record_every * stepper.record_stride) != 0:
            continue
        stepper.monitor(state, log)
        row = log.row(
            state.step, state.time, finished, state.travel, state.nodes, step.contacts,
            state.energy, step.iterations, step.time_step,
        )  # fmt: skip
        _snapshot(state, finished, log.record(row), log)
        if ended:
            try:
                stepper.stage_done(state, finished, log)
            except CompactionError:
                log.checkpoint(state.to_checkpoint())
                raise
        if log.checkpoint_due():
            log.checkpoint(state.to_checkpoint())
    log.checkpoint(state.to_checkpoint())
    return state, "completed"


def _warn_penetration(stepper: Stepper, state: SolverState, contacts, log: RunLog) -> None:
    if contacts.max_penetration_fraction > stepper.penetration_warning:
        log.warn(
            f"penetration reached {contacts.max_penetration_fraction:.3f} of the element "
            f"size (step {state.step}, above {stepper.penetration_warning}): "
            f"{stepper.penetration_remedy}",
            "penetration",
        )


def _stage_over(stepper: Stepper, state: SolverState, step: Step, program, log: RunLog) -> bool:
    """Whether the step just taken ends its stage."""
    contacts = step.contacts
    if state.stage == LOAD:
        return step.reached_end or contacts.top_force / log.punch_area >= program.target_pressure
    if state.stage != RELEASE:
        return step.reached_end
    # release: the punch has let go (and, with release_bottom_fraction, the compact has
    # unloaded: a punch that retracts faster than the compact springs back loses contact while
    # the compact is still loaded; the stage then goes on until the bottom punch carries at most
    # that fraction of the peak load)
    fraction = stepper.release_bottom_fraction
    peak_force = log.stats.peak_pressure * log.punch_area
    if contacts.top_force <= 0.0 and (
        fraction is None or abs(contacts.bottom_force) <= fraction * peak_force
    ):
        return True
    if state.travel <= 0.0:
        log.warn("the punch went back to its initial position before the force vanished")
        return True
    return False


def _next_stage(stepper: Stepper, state: SolverState, program, log: RunLog) -> None:
    """Move ``state`` to the stage after its own (the loading's end: its peak travel and the
    compact's height along the punch axis there)."""
    if state.stage == LOAD:
        state.peak_travel = state.travel
        log.stats.peak_compact_height = float(np.ptp(state.nodes[:, -1]))
    state.stage = program.next_stage(state.stage)
    state.stage_start = state.time
    stepper.stage_changed(state)


def _snapshot(state: SolverState, finished: str, due: bool, log: RunLog) -> None:
    """The snapshot of a recorded row, if any: at the peak load, at the end, or when due."""
    if finished == LOAD and state.stage != LOAD:
        label = "peak load"
    elif state.stage == DONE:
        label = "end"
    elif due:
        label = "periodic"
    else:
        return
    fields = element_fields(state.stress, state.plastic_strain, log.model.element.gauss_weights)
    log.snapshot(state.step, state.time, state.nodes, fields, label, state.contact_force)
