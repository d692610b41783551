"""Implicit quasi-static compaction: punch-displacement increments with adaptive size.

Each increment moves the top punch (by the loading program) and solves equilibrium by
Newton–Raphson with the consistent tangent and line search (:mod:`mpfem.compaction.increment`).
Increment control (MSC Marc style): an increment converged in at most ``easy_iterations`` grows
the next one by ``growth`` (up to ``max_increment``); a failed one (no convergence, inverted
element) is retried at ``cutback`` times the size; after ``max_cutbacks`` consecutive failures
or below ``min_increment`` the run writes a checkpoint and stops with a CompactionError saying
what to change; a singular tangent (a particle that nothing holds, without stabilisation) stops
it at once, as no increment size cures it. The predictor is the last increment's displacement
scaled to the new size, reset at a stage change.

``[solver] step_limit`` (off by default) is a trust region on Newton's steps: a step whose
largest dof change exceeds step_limit x the median element size (:func:`median_element_size`),
or the increment's punch travel if that is longer, is shortened to it before the line search.
A disc held by little but inertia and frictionless contacts gets Newton steps of 0.1-6 mm at
fineness 12 (element size 0.144 mm), far beyond where its linearised contacts hold, which the
residual line search then cuts to 1-6% of their length, iteration after iteration. Measured
2026-12-25 with step_limit = 0.07 against 0, two runs at a time beside other runs: the
frictionless 4 x 4 lattice of benchmarks/bench_frictionless_lattice.py (fineness 12), seeds 1
and 2, 1735 and 2376 linear solves against 2023 and 2344 (6% fewer in all); the 65-disc random
Cu packing (fineness 8, mu 0.2, to rho 0.97 and released) 3149 against 3120 solves in 552.5
against 584.8 s (fewer line-search trials). P moves by as much as the increments move it on
these rearranging scenes (at rho 0.95 +8.0 / -4.6 MPa on the lattice's seeds, -3.3 MPa on the
packing). The gain is too small to re-date the studies' full-size numbers, so the default
stays 0.

``[solver] dynamics = "backward_euler"`` adds the nodes' inertia (implicit dynamics, as
Abaqus/Standard's quasi-static dynamic application): each increment is then a backward-Euler
time step, the nodes carry velocities u / dt from step to step, and the history and summary
report the kinetic energy and the method's numerical dissipation. Where a particle rearranges,
a cut-back increment is a shorter time step, in which inertia holds the particle more firmly
(M / dt^2 grows), so cutbacks cure what they could not in the quasi-static form.

:class:`ImplicitStepper` is the implicit stepper of the loading driver
(:mod:`mpfem.compaction.driver`), which owns the stages, rows, snapshots and checkpoints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpfem.assembly import sparsity_pattern
from mpfem.compaction.bookkeeping import RunLog
from mpfem.compaction.die_contact import evaluate_contacts
from mpfem.compaction.driver import Stage, Step, StepFailure
from mpfem.compaction.explicit import KINETIC_RATIO_FROM_TRAVEL
from mpfem.compaction.increment import (
    Inertia,
    SingularTangentError,
    solve_increment,
    stabilisation_stiffness,
)
from mpfem.compaction.loading import HOLD, LOAD, RELEASE, LoadingProgram
from mpfem.compaction.model import CompactionModel
from mpfem.compaction.quasi_static import kinetic_estimate
from mpfem.compaction.state import SolverState
from mpfem.contact import ContactParameterError
from mpfem.element import HEX8, ElementInversionError, HexState, QuadState
from mpfem.element.measures import element_measures
from mpfem.scene.solver import ImplicitOptions
from mpfem.solver.explicit import kinetic_energy
from mpfem.solver.static import NewtonConvergenceError

# a stage remainder below this fraction of an increment is merged into it
MERGE_FRACTION = 0.01
# stabilisation energy above this fraction of the internal energy is warned about
STABILISATION_WARNING = 0.01
# backward Euler's automatic mass scaling: the compact's scaled mass at the punch speed carries
# this fraction of the work of compaction (kinetic_estimate). On the 65-disc random Cu packing
# (seed 1, fineness 8, smooth contact, to rho 0.95 and released) the estimate of mass x1e6 /
# 1e7 / 1e8 is 8.3e-5 / 8.3e-4 / 8.3e-3: all three complete, in 446 / 261 / 192 increments,
# P at rho 0.80-0.95 within -1.7 to +4.4% of a quasi-static explicit run, backward Euler's
# dissipation 0.2% (x1e6) to 2.9% (x1e8) of the internal energy
AUTOMATIC_KINETIC_ESTIMATE = 1e-3


def material_state_class(model: CompactionModel) -> type[QuadState] | type[HexState]:
    """The Gauss-point material state of the model's F-bar element (QuadState, HexState)."""
    return HexState if model.element is HEX8 else QuadState


def initial_implicit_state(model: CompactionModel, options: ImplicitOptions) -> SolverState:
    """Virgin state at t = 0: undeformed mesh, no stress, no contact history (material state
    and stress per Gauss point of the model's element: (m, 4, 4) Q4, (m, 9, 4) Q9, (m, 8, 6)
    Hex8)."""
    m = model.mesh.n_elements
    if model.element is HEX8:
        quad = HexState.initial(m)
    else:
        quad = QuadState.initial(m, model.element.n_gauss)
    initial, _, _ = options.increments(model.initial_height)
    components = 6 if model.dim == 3 else 4
    return SolverState.at_rest(
        model.mesh.nodes,
        model.boundary.n_slaves,
        (quad.elastic_left_cauchy_green, quad.equivalent_plastic_strain),
        np.zeros((m, model.element.n_gauss, components)),
        time_step=initial / model.nominal_speed,
        n_planes=len(model.plane_names),
    )


def _affine_predictor(model: CompactionModel, nodes: np.ndarray, travel: float) -> np.ndarray:
    """u (d n,) of a uniform compression along the punch axis (the last coordinate) by the
    punch travel (mm): the first increment's predictor, which has no previous increment to
    scale."""
    u = np.zeros_like(nodes)
    u[:, -1] = -travel * nodes[:, -1] / model.initial_height
    return u.ravel()


def _failure_message(
    error: Exception, model: CompactionModel, state: SolverState, dt, speed, dynamics: str
):
    cause = error.__cause__ if isinstance(error.__cause__, ElementInversionError) else error
    where = ""
    if isinstance(cause, ElementInversionError):
        body = int(model.mesh.element_body[cause.element])
        where = f" (element {cause.element} of particle {body} inverted)"
    rearrangement = ""
    if dynamics == "none":
        rearrangement = (
            '; where particles rearrange, [solver] dynamics = "backward_euler" with [contact] '
            'surface = "smooth"'
        )
    return (
        f"implicit increment {state.step + 1} in stage {state.stage!r} at punch travel "
        f"{state.travel:.6g} mm failed{where}: {error}. Increment {dt * speed:.3e} mm after "
        f"the allowed cutbacks. Try a smaller initial_increment / max_increment, more "
        f"max_iterations, a lower [contact] penalty_factor, a finer mesh, [mesh] rotation = 0 "
        f"on a turned mesh coarser than fineness 12, or a larger stabilisation (it biases the "
        f"pressure: 1e-4 raised it by 3-20% on a 16-disc Cu compact){rearrangement}"
    )


def _singular_message(model: CompactionModel, state: SolverState, height: float, beta: float):
    """The error of a singular tangent, naming the particles that touch nothing at the start of
    the increment (their rigid-body motion is what nothing holds)."""
    contacts = evaluate_contacts(model, state.nodes, state.nodes, height, state.contacts, 1.0, True)
    touched = np.unique(contacts.rows[contacts.values != 0.0] // state.nodes.shape[1])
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


def _commit(
    state: SolverState, inc, dt: float, travel: float, height: float, mass: np.ndarray | None
) -> None:
    """Advance the state by a converged increment (energies included); ``mass`` (n,) the
    lumped masses of a backward-Euler run (tonne per mm), None for a quasi-static one."""
    dx = inc.nodes - state.nodes
    # the stabilisation and inertia forces S u + M a by the trapezoidal rule of the contact
    # and internal work (state.viscous_force holds the last increment's); what of their work
    # the kinetic energy does not hold is numerical dissipation
    damping = inc.stabilisation_force + inc.inertia_force
    work = 0.5 * float(np.sum((state.viscous_force + damping) * dx))
    kinetic = 0.0
    if mass is not None:
        state.velocity = dx / dt
        kinetic = kinetic_energy(mass, state.velocity)
    state.energy.advance(
        dx,
        (state.internal_force, inc.internal_force),
        (state.contact_force, inc.contacts.force),
        (state.top_force, inc.contacts.top_force),
        travel - state.travel,
        work - (kinetic - state.energy.kinetic),
        kinetic,
        inc.contacts.penalty_energy,
    )
    state.viscous_force = damping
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


def median_element_size(model: CompactionModel) -> float:
    """The median element size of the model's mesh, mm: the square root of the element areas'
    median (3D: the cube root of the volumes'), the length ``[solver] step_limit`` scales."""
    measure = np.abs(element_measures(model.element, model.mesh.nodes, model.mesh.elements))
    return float(np.median(measure)) ** (1.0 / model.mesh.nodes.shape[1])


def automatic_mass_scaling(
    model: CompactionModel, program: LoadingProgram, estimate: float = AUTOMATIC_KINETIC_ESTIMATE
) -> float:
    """The mass scaling of ``[solver] mass_scaling = 0`` (backward Euler): the factor (>= 1) at
    which the compact's mass moving at the punch speed would carry ``estimate`` (a fraction,
    ``[solver] kinetic_estimate``, by default AUTOMATIC_KINETIC_ESTIMATE) of the work of
    compaction (:func:`mpfem.compaction.quasi_static.kinetic_estimate`).

    With a travel increment d = v dt the inertia stiffness M / dt^2 = M v^2 / d^2 is
    2 x estimate x work / d^2, so fixing the estimate fixes how firmly inertia holds a
    rearranging particle at a given increment, whatever the punch speed."""
    area = element_measures(model.element, model.mesh.nodes, model.mesh.elements)
    masses = _Masses(model.node_mass, area, 0.0)
    real = kinetic_estimate(model, masses, program.speed, program.target_displacement)
    if not np.isfinite(real) or real <= 0.0:
        return 1.0
    return max(1.0, estimate / real)


@dataclass(frozen=True)
class _Masses:
    """The masses kinetic_estimate reads (mpfem.compaction.quasi_static.ExplicitMasses)."""

    mass: np.ndarray
    area0: np.ndarray
    added_mass_fraction: float


class ImplicitStepper:
    """Newton increments of the punch travel, with growth and cutbacks (the module docstring),
    behind the driver's :class:`~mpfem.compaction.driver.Stepper` protocol."""

    record_stride = 1
    release_bottom_fraction = None
    penetration_remedy = "raise [contact] penalty_factor or set augmented_lagrangian = true"

    def __init__(self, model: CompactionModel, options: ImplicitOptions) -> None:
        self.model = model
        self.options = options
        self.max_steps = options.max_steps
        self.penetration_warning = options.penetration_warning
        self.initial, self.largest, self.smallest = options.increments(model.initial_height)

    def initial_state(self) -> SolverState:
        """Virgin state at t = 0 (see :func:`initial_implicit_state`)."""
        return initial_implicit_state(self.model, self.options)

    def begin(self, state: SolverState, program: LoadingProgram, log: RunLog) -> None:
        """Sparsity pattern, stabilisation and the increment sizes of the stages."""
        model, options = self.model, self.options
        self.pattern = sparsity_pattern(model.mesh.elements, model.mesh.n_nodes, model.element)
        self.stabilisation = stabilisation_stiffness(model, options.stabilisation)
        self.speed = program.speed
        self.release_dt = self.initial / 4.0 / self.speed
        self.hold_dt = program.hold_time / max(options.hold_increments, 1)
        self.step_limit = 0.0
        if options.step_limit > 0.0:
            self.step_limit = options.step_limit * median_element_size(model)
        self.mass = None
        self.mass_scaling = 0.0
        travel = min(program.target_displacement, model.initial_height)
        self.judge_from = KINETIC_RATIO_FROM_TRAVEL * travel
        if options.dynamics == "backward_euler":
            estimate = options.kinetic_estimate or AUTOMATIC_KINETIC_ESTIMATE
            self.mass_scaling = options.mass_scaling or automatic_mass_scaling(
                model, program, estimate
            )
            self.mass = model.node_mass * self.mass_scaling

    def advance(self, state: SolverState, stage: Stage, log: RunLog) -> Step:
        """One converged increment, cut back until one converges (StepFailure after
        max_cutbacks or below min_increment, or at once on a singular tangent)."""
        model, options, speed = self.model, self.options, self.speed
        consecutive = 0
        while True:
            dt, travel, ends = self._plan(state, stage)
            height = model.initial_height - travel
            scale = dt / state.previous_time_step if state.previous_time_step > 0.0 else 0.0
            start = (scale * state.previous_increment).ravel()
            if state.step == 0 and state.stage == LOAD:
                start = _affine_predictor(model, state.nodes, travel - state.travel)
            quad_state = material_state_class(model)(
                state.elastic_left_cauchy_green, state.plastic_strain
            )
            inertia = None
            if self.mass is not None:
                inertia = Inertia.backward_euler(self.mass, state.velocity, dt)
            try:
                inc = solve_increment(
                    model, state.nodes, quad_state, state.contacts, height, dt, start,
                    self.stabilisation, self.pattern, options, state.step + 1, inertia,
                    step_limit=self._step_limit(travel - state.travel),
                )  # fmt: skip
                break
            except SingularTangentError as error:
                message = _singular_message(model, state, height, options.stabilisation)
                raise StepFailure(message, state) from error
            except (NewtonConvergenceError, ElementInversionError, ContactParameterError) as error:
                log.stats.cutbacks += 1
                consecutive += 1
                state.time_step = dt * options.cutback
                if consecutive > options.max_cutbacks or state.time_step * speed < self.smallest:
                    message = _failure_message(error, model, state, dt, speed, options.dynamics)
                    raise StepFailure(message, state) from error
        _commit(state, inc, dt, travel, height, self.mass)
        if inc.iterations <= options.easy_iterations and not ends and state.stage != HOLD:
            state.time_step = min(state.time_step * options.growth, self.largest / speed)
        return Step(inc.contacts, ends, inc.iterations, dt)

    def _step_limit(self, travel: float) -> float:
        """The Newton step limit of an increment of ``travel`` mm of punch travel, mm: the
        ``step_limit`` length or the travel if longer; 0 (none) where step_limit is 0."""
        return max(self.step_limit, abs(travel)) if self.step_limit > 0.0 else 0.0

    def _plan(self, state: SolverState, stage: Stage) -> tuple[float, float, bool]:
        """(dt, new punch travel, whether the increment ends its stage by time) of the next
        try: the current size, the whole rest of the stage where it is within MERGE_FRACTION
        of it; the release at most release_dt."""
        if stage.name == RELEASE:
            dt = min(state.time_step, self.release_dt)
            return dt, stage.travel(state.time + dt), False
        remaining = stage.end_time - state.time
        dt = state.time_step
        ends = remaining <= dt * (1.0 + MERGE_FRACTION)
        dt = remaining if ends else dt
        return dt, stage.travel(state.time + dt), ends

    def stage_changed(self, state: SolverState) -> None:
        """A new stage starts with no predictor, at the hold's or the initial size."""
        state.previous_increment = np.zeros_like(state.previous_increment)
        state.previous_time_step = 0.0
        state.time_step = self.hold_dt if state.stage == HOLD else self.initial / self.speed

    def monitor(self, state: SolverState, log: RunLog) -> None:
        """The largest kinetic / internal energy of a backward-Euler run (the statistics'
        max_kinetic_to_internal), once the punch has done KINETIC_RATIO_FROM_TRAVEL of its
        travel (before it the compact stores next to nothing)."""
        if self.mass is None or state.travel < self.judge_from:
            return
        if state.energy.internal > 0.0:
            ratio = state.energy.kinetic / state.energy.internal
            log.stats.max_kinetic_ratio = max(log.stats.max_kinetic_ratio, ratio)

    def stage_done(self, state: SolverState, finished: str, log: RunLog) -> None:
        """Nothing beyond the driver's checks."""

    def summary(self, state: SolverState, log: RunLog) -> dict[str, dict]:
        """The mass scaling of a backward-Euler run (statistics); warns when the stabilisation
        (and backward Euler's damping) took more than STABILISATION_WARNING of the internal
        energy."""
        energy = state.energy
        stabilisation = energy.numerical / energy.internal if energy.internal > 0.0 else 0.0
        if stabilisation > STABILISATION_WARNING:
            if self.mass is None:
                log.warn(
                    f"stabilisation energy is {stabilisation:.2%} of the internal energy "
                    f"(above {STABILISATION_WARNING:.0%}): lower [solver] stabilisation"
                )
            else:
                log.warn(
                    f"numerical dissipation (backward Euler's damping and the stabilisation) "
                    f"is {stabilisation:.2%} of the internal energy (above "
                    f"{STABILISATION_WARNING:.0%}): lower [solver] mass_scaling or "
                    "stabilisation"
                )
        if self.mass is None:
            return {}
        return {"statistics": {"mass_scaling": self.mass_scaling}}
