"""Explicit dynamic compaction: central differences with a lumped (optionally scaled) mass.

Velocity-Verlet form of central differences, per step (dt may change between steps)::

    v_{n+1/2} = v_n + dt/2 a_n,   x_{n+1} = x_n + dt v_{n+1/2},
    a_{n+1} = (f_c - f_int - f_bv)(x_{n+1}) / m,   v_{n+1} = v_{n+1/2} + dt/2 a_{n+1},

f_int from the element of ``options.element``: the F-bar Q4 with 2x2 Gauss points of the
implicit solver (internal force only, state per Gauss point) or one-point quads with
Flanagan–Belytschko hourglass control (state per element), f_bv the bulk viscosity, f_c the contact
forces with the punch at its programmed position at t_{n+1}. The step is safety x the stable
step (:mod:`mpfem.compaction.dynamics`), updated every ``stable_step_every`` steps; a fixed
``time_step`` above the stable step is refused unless ``force_time_step``. Monitors: the energy
balance W_c - W_int - E_kin - D_bv (a relative error above ``energy_balance_limit`` or a
non-finite value stops the run with a CompactionError), and kinetic / internal energy for the
quasi-static claim (warned above ``kinetic_ratio_limit``). A quasi-static run (the default) is
refused before its first step when the kinetic energy of its scaled mass at the punch speed
would be a large share of the work of compaction, and fails when kinetic / internal energy at
the end of the loading exceeds ``kinetic_ratio_stop`` (:mod:`mpfem.compaction.quasi_static`).

The step is :func:`mpfem.solver.explicit.central_difference_step`; :class:`ExplicitStepper` is
the explicit stepper of the loading driver (:mod:`mpfem.compaction.driver`), which owns the
stages, rows, snapshots and checkpoints. Its own stage rules: the last load step is shortened
to end at the target travel, and the release waits for the bottom punch to unload too.

Hex8 models (3D, ``model.element`` HEX8) take the F-bar Hex8 with 2x2x2 Gauss points
(internal force only) and the Hex8 stable step and bulk viscosity of
:mod:`mpfem.compaction.dynamics`; there is no one-point hexahedron, so ``element =
"onepoint"`` is refused in 3D.

Quad9 models (2D, ``[mesh] order = 2``) take the F-bar Q9 of the implicit solver (3 x 3 Gauss
points, the dilatation projected on {1, xi, eta}; internal force only), its lumped row-sum
masses, the element-eigenvalue stable step and the Gauss-integrated bulk viscosity of
:mod:`mpfem.compaction.dynamics`; there is no one-point Q9, so ``element = "onepoint"`` is
refused for them too.
"""

from __future__ import annotations

import numpy as np

from mpfem.assembly import assemble_vector
from mpfem.compaction.bookkeeping import CompactionError, RunLog
from mpfem.compaction.die_contact import evaluate_contacts
from mpfem.compaction.driver import Stage, Step, StepFailure
from mpfem.compaction.dynamics import (
    QuadCorners,
    bulk_viscosity_force,
    bulk_viscosity_force_solid,
    scaled_density,
    stable_step,
)
from mpfem.compaction.loading import LOAD, LoadingProgram
from mpfem.compaction.model import CompactionModel
from mpfem.compaction.quasi_static import check_end_of_loading, check_quasi_static
from mpfem.compaction.state import SolverState
from mpfem.contact import ArctanCoulomb, tributary_measures
from mpfem.element import (
    HEX8,
    QUAD4,
    ElementInversionError,
    HexState,
    OnePointState,
    QuadState,
    element_measures,
    fbar_hex_forces,
    fbar_quad_forces,
    onepoint_quad_forces,
)
from mpfem.element.mass import element_lumped_masses, lumped_mass
from mpfem.element.shape import element_chunks
from mpfem.element.types import QUAD9
from mpfem.material.flow_stress import p_wave_modulus
from mpfem.scene.solver import ExplicitOptions
from mpfem.solver.explicit import TimeStepError, central_difference_step, kinetic_energy

# explicit runs record every record_every x RECORD_STRIDE steps (scene [output] record_every)
RECORD_STRIDE = 100
# strain whose elastic energy sets the scale below which the energy balance is not judged
# (or the kinetic energy of the compact at the punch speed, if larger)
BALANCE_FLOOR_STRAIN = 1e-3
# release ends when the bottom punch carries less than this fraction of the peak punch force
RELEASE_BOTTOM_FRACTION = 0.01
# the kinetic / internal ratio is judged once the punch has done this fraction of its travel
KINETIC_RATIO_FROM_TRAVEL = 0.1
# contact pressure (MPa) that the compactions reach over most of their run: P is 98-117 MPa at
# rho 0.80 in the 16-disc Cu compact (benchmarks/bench_mesh_convergence.py), and the contact
# pressures are above the punch pressure. An arctan friction law that chatters below it is
# warned about (arctan_chatter_pressure).
CHATTER_PRESSURE_SCALE = 100.0


class ExplicitSetup:
    """Masses, densities and moduli of an explicit run, derived once from model and options."""

    def __init__(self, model: CompactionModel, options: ExplicitOptions) -> None:
        if model.settings.augmented:
            raise CompactionError(
                "the explicit solver uses the pure penalty: set [contact] augmented_lagrangian "
                "= false (or use the implicit solver)"
            )
        if not model.has_density:
            raise CompactionError("the explicit solver needs density (g/cm^3) for every material")
        self.element = explicit_element(model, options)
        mesh = model.mesh
        self.density = scaled_density(
            model,
            options.mass_scaling,
            options.target_time_step,
            options.safety_factor,
            options.bulk_viscosity_linear,
        )
        self.mass = lumped_mass(mesh.nodes, mesh.elements, self.density, model.element)
        # Quad9: the element masses of the stable step's element bound, fixed for the run
        self.element_masses = (
            element_lumped_masses(mesh.nodes, mesh.elements, self.density, model.element)
            if model.element is QUAD9
            else None
        )
        self.added_mass_fraction = float(self.mass.sum() / model.node_mass.sum() - 1.0)
        # initial element areas (mm^2) or volumes (mm^3)
        self.area0 = element_measures(model.element, mesh.nodes, mesh.elements)
        self.corners = QuadCorners(mesh.elements) if model.element is QUAD4 else None
        # the one-point element loop's parallel chunks: whole bodies, which share no node
        self.chunks = element_chunks(mesh.n_elements, mesh.body_element_start)
        self.modulus = p_wave_modulus(model.params)
        # velocity components held at zero: x of the cut faces of half discs (mirror planes),
        # the point constraints of a 3D body
        self.held = model.held_components
        # the configuration whose signed areas were computed last, and those areas: a step's
        # current configuration is the next step's t_n (the solver never writes into it)
        self._areas_of: np.ndarray | None = None
        self._areas: np.ndarray | None = None

    def areas_at(self, nodes: np.ndarray) -> np.ndarray | None:
        """The signed element areas (m,) at ``nodes`` if this very array was the last one
        measured (:meth:`remember_areas`), else None, mm^2."""
        return self._areas if nodes is self._areas_of else None

    def remember_areas(self, nodes: np.ndarray, areas: np.ndarray) -> None:
        """Keep the signed element areas (m,) of the configuration ``nodes``, mm^2."""
        self._areas_of, self._areas = nodes, areas

    def time_step(self, model: CompactionModel, nodes: np.ndarray, options: ExplicitOptions):
        """The step to use (s) and the stable step (s) in the configuration ``nodes``."""
        stable = stable_step(
            model, nodes, self.density, self.mass, options.bulk_viscosity_linear,
            self.element_masses,
        )  # fmt: skip
        if options.time_step > 0.0:
            if options.time_step > stable and not options.force_time_step:
                raise TimeStepError(
                    f"time_step {options.time_step:.4e} s exceeds the stable step {stable:.4e} s "
                    "(penalty contact and bulk viscosity included); lower it, use mass_scaling, "
                    "or set force_time_step = true"
                )
            return options.time_step, stable
        return options.safety_factor * stable, stable


def arctan_chatter_pressure(model: CompactionModel, mass: np.ndarray, dt: float) -> float | None:
    """Contact pressure (MPa) above which the model's arctan friction chatters in explicit steps
    of ``dt`` s with the nodal masses ``mass`` (n,) tonne; None without an arctan law.

    Near stick the arctan traction on a slave of tributary measure L is a damper of slope
    c = mu p L (2 / pi) / v_c (N s / mm); a central-difference step integrates a damper on a
    mass m without reversing the velocity only while c dt / m < 1. The pressure where
    c dt / m = 1, p_1 = pi m v_c / (2 mu L dt), is taken at the median m / L of the slaves
    (benchmarks/bench_friction_chatter.py measures the reversals themselves)."""
    laws = [model.settings.particle_friction, model.settings.plane_friction, model.punch_friction]
    arctan = [law for law in laws if isinstance(law, ArctanCoulomb) and law.coefficient > 0.0]
    if not arctan:
        return None
    boundary = model.boundary
    measure = tributary_measures(boundary, model.mesh.nodes)
    mass_per_measure = float(np.median(mass[boundary.slave_nodes] / measure))
    return min(
        np.pi * mass_per_measure * law.sliding_velocity / (2.0 * law.coefficient * dt)
        for law in arctan
    )


def explicit_element(model: CompactionModel, options: ExplicitOptions) -> str:
    """The explicit element the model runs, "fbar" or "onepoint": ``options.element``, with
    "auto" resolved by the mesh (onepoint on Quad4, fbar on Quad9 and Hex8); an element the
    mesh has no form of is refused with a CompactionError."""
    choice = options.element
    if choice == "auto":
        return "onepoint" if model.element is QUAD4 else "fbar"
    if model.element is HEX8 and choice != "fbar":
        raise CompactionError(
            f'[solver] element = "{choice}" has no 3D counterpart (there is no one-point '
            'hexahedron): a Hex8 model takes element = "fbar" (or "auto")'
        )
    if model.element is not QUAD4 and choice != "fbar":
        raise CompactionError(
            f'[solver] element = "{choice}" is a bilinear quad: a {model.element.name} model '
            '([mesh] order = 2) takes element = "fbar" (or "auto")'
        )
    return choice


def initial_explicit_state(model: CompactionModel, options: ExplicitOptions) -> SolverState:
    """Virgin state at rest at t = 0 (material state per Gauss point for ``element = "fbar"``,
    per element for "onepoint"; Hex8 models: per Gauss point of the F-bar Hex8)."""
    m = model.mesh.n_elements
    element = explicit_element(model, options)
    if model.element is HEX8:
        hexes = HexState.initial(m)
        return SolverState.at_rest(
            model.mesh.nodes,
            model.boundary.n_slaves,
            (hexes.elastic_left_cauchy_green, hexes.equivalent_plastic_strain),
            np.zeros((m, HEX8.n_gauss, 6)),
            time_step=0.0,
            n_planes=len(model.plane_names),
        )
    onepoint = OnePointState.initial(m)
    if element == "fbar":
        points = model.element.n_gauss
        quad = QuadState.initial(m, points)
        material = quad.elastic_left_cauchy_green, quad.equivalent_plastic_strain
        stress = np.zeros((m, points, 4))
    else:
        material = onepoint.elastic_left_cauchy_green, onepoint.equivalent_plastic_strain
        stress = np.zeros((m, 4))
    return SolverState.at_rest(
        model.mesh.nodes, model.boundary.n_segments, material, stress, time_step=0.0
    )


def _internal_force(
    model, options, element: str, state: SolverState, nodes: np.ndarray, dt, chunks=None
):
    """Nodal internal force (n, d) at ``nodes`` of the explicit ``element`` ("fbar" or
    "onepoint"); stores the new material state in ``state``. ``chunks``: the one-point loop's
    parallel chunks of whole bodies (ExplicitSetup.chunks; None: one thread)."""
    elements = model.mesh.elements
    if model.element is HEX8:
        hex_n = HexState(state.elastic_left_cauchy_green, state.plastic_strain)
        hexes = fbar_hex_forces(nodes, state.nodes, elements, model.params, hex_n, dt, False)
        state.elastic_left_cauchy_green = hexes.state.elastic_left_cauchy_green
        state.plastic_strain = hexes.state.equivalent_plastic_strain
        state.stress = hexes.stress
        f_int = assemble_vector(elements, hexes.internal_force, len(nodes), HEX8)
        return f_int.reshape(nodes.shape)
    if element == "fbar":
        quad_n = QuadState(state.elastic_left_cauchy_green, state.plastic_strain)
        quad = fbar_quad_forces(
            nodes, state.nodes, elements, model.params, quad_n, dt, tangent=False,
            element=model.element,
        )  # fmt: skip
        state.elastic_left_cauchy_green = quad.state.elastic_left_cauchy_green
        state.plastic_strain = quad.state.equivalent_plastic_strain
        state.stress = quad.stress
        f_int = assemble_vector(elements, quad.internal_force, len(nodes), model.element)
        return f_int.reshape(nodes.shape)
    onepoint_n = OnePointState(
        state.elastic_left_cauchy_green,
        state.plastic_strain,
        state.hourglass_force,
        state.hourglass_work,
    )
    f_int, stress, onepoint = onepoint_quad_forces(
        nodes, state.nodes, elements, model.params, onepoint_n, dt, options.hourglass_coefficient,
        chunks,
    )  # fmt: skip
    state.elastic_left_cauchy_green = onepoint.elastic_left_cauchy_green
    state.plastic_strain = onepoint.equivalent_plastic_strain
    state.hourglass_force = onepoint.hourglass_force
    state.hourglass_work = onepoint.hourglass_work
    state.stress = stress
    return f_int


def _step(model, setup, options, stage: Stage, state: SolverState, dt: float):
    """One central-difference step with the punch at its programmed travel at t_{n+1}; returns
    the contacts at t_{n+1}."""
    time = state.time + dt
    travel = stage.travel(time)
    if stage.name == LOAD:
        travel = min(travel, stage.target_travel)
    height = model.initial_height - travel

    def force(nodes, nodes_n, solver_state):
        """Net nodal force f_c - f_int - f_bv at ``nodes``; the material state goes into
        ``solver_state``."""
        f_int = _internal_force(
            model, options, setup.element, solver_state, nodes, dt, setup.chunks
        )
        if model.element is not QUAD4:
            f_bv, volumes = bulk_viscosity_force_solid(
                nodes, nodes_n, model.mesh.elements, setup.density, setup.area0, setup.modulus,
                dt, options.bulk_viscosity_linear, options.bulk_viscosity_quadratic,
                setup.areas_at(nodes_n), model.element,
            )  # fmt: skip
            setup.remember_areas(nodes, volumes)
            contacts = evaluate_contacts(
                model, nodes, nodes_n, height, solver_state.contacts, dt, False
            )
            return contacts.force - f_int - f_bv, solver_state, (f_int, f_bv, contacts)
        f_bv, areas = bulk_viscosity_force(
            nodes, nodes_n, model.mesh.elements, setup.density, setup.area0, setup.modulus, dt,
            options.bulk_viscosity_linear, options.bulk_viscosity_quadratic,
            setup.areas_at(nodes_n), with_areas=True, corners=setup.corners,
        )  # fmt: skip
        setup.remember_areas(nodes, areas)
        contacts = evaluate_contacts(
            model, nodes, nodes_n, height, solver_state.contacts, dt, False
        )
        return contacts.force - f_int - f_bv, solver_state, (f_int, f_bv, contacts)

    net_n = state.contact_force - state.internal_force - state.viscous_force
    nodes, velocity, _, _, (f_int, f_bv, contacts) = central_difference_step(
        force, state.nodes, state.velocity, net_n, setup.mass, dt, state, setup.held
    )
    dx = nodes - state.nodes
    state.energy.advance(
        dx,
        (state.internal_force, f_int),
        (state.contact_force, contacts.force),
        (state.top_force, contacts.top_force),
        travel - state.travel,
        0.5 * float(np.sum((state.viscous_force + f_bv) * dx)),
        kinetic_energy(setup.mass, velocity),
        contacts.penalty_energy,
    )
    state.nodes, state.velocity, state.time, state.travel = nodes, velocity, time, travel
    state.internal_force, state.viscous_force = f_int, f_bv
    state.contact_force, state.top_force = contacts.force, contacts.top_force
    state.contacts = contacts.next_states(False)
    state.previous_time_step = dt
    state.step += 1
    return contacts


def _last_load_step(state: SolverState, stage: Stage, dt: float) -> float:
    """The step (s) that ends the loading exactly at the target travel: shortened so that the
    punch and the nodes move together. Clamping the punch travel instead stops the punch within
    a full step while the nodes move on, relieving the penalty springs under it: that last
    step's recorded pressure fell by 10% (one Cu disc, 2000 mm/s). A displacement curve that
    ends at the target never passes it (the curve holds its last value), so there the step ends
    at the curve's end time instead (the 3D brick's last load row was 21% low without it)."""
    if stage.name != LOAD:
        return dt
    target = stage.target_travel
    ahead = stage.travel(state.time + dt)
    if ahead > target > state.travel:
        return dt * (target - state.travel) / (ahead - state.travel)
    if state.time + dt > stage.end_time > state.time:
        # a displacement curve that ends at the target holds the punch there (np.interp clamps
        # at the curve's end), so the travel never passes the target: end on the curve's time
        return stage.end_time - state.time
    return dt


def _balance_floor(model: CompactionModel, setup: ExplicitSetup, speed: float) -> float:
    """Energy scale (N mm / mm) below which the energy balance is not judged: the larger of the
    elastic energy of the solid at a strain of BALANCE_FLOOR_STRAIN and the kinetic energy of
    the compact (scaled masses) moving at the punch speed ``speed`` (mm/s)."""
    elastic = 0.5 * model.largest_modulus * BALANCE_FLOOR_STRAIN**2 * model.solid_area
    return max(elastic, 0.5 * float(setup.mass.sum()) * speed**2)


def _check_energy(state: SolverState, options: ExplicitOptions, floor: float) -> None:
    """Stop on non-finite values or an energy-balance violation.

    The error is judged relative to the largest of the external work, the internal and kinetic
    energies and a floor (:func:`_balance_floor`). With a constant step the balance error of
    central differences is exactly -dt^2/8 F M^-1 F (F the net nodal force): the kinetic energy
    of half a step's velocity change, which no work pays for. The floor keeps it from counting
    while little work is done: in the first steps, and where the punch strikes nodes at rest
    (F = k v dt for a penalty spring k and punch speed v, an error of (omega dt)^4 / 4 <= 1.3
    times the struck nodes' kinetic energy at speed v, omega^2 = k / m, omega dt <= 2 x 0.8 x
    0.94), which grows with mass scaling and punch speed like the compact's 1/2 M v^2. An
    unstable step makes F, and with it the error, grow past any floor within a few steps.
    """
    energy = state.energy
    scale = max(abs(energy.external), energy.internal, energy.kinetic, floor)
    error = abs(energy.balance_error)
    finite = np.isfinite(energy.kinetic) and np.isfinite(error)
    if finite and error <= options.energy_balance_limit * scale:
        return
    what = "non-finite energies" if not finite else f"energy balance error {error / scale:.3e}"
    raise CompactionError(
        f"explicit step {state.step} (t = {state.time:.6e} s, stage {state.stage!r}): {what} "
        f"(limit {options.energy_balance_limit}); the integration is unstable or the penalty "
        "contact too stiff: lower safety_factor or time_step, lower [contact] penalty_factor, "
        "raise bulk_viscosity_linear, or use mass scaling"
    )


class ExplicitStepper:
    """Central-difference steps (the module docstring) behind the driver's
    :class:`~mpfem.compaction.driver.Stepper` protocol. Construction checks the model
    (penalty contact, densities) and derives the masses (:class:`ExplicitSetup`)."""

    record_stride = RECORD_STRIDE
    release_bottom_fraction = RELEASE_BOTTOM_FRACTION
    penetration_remedy = "raise [contact] penalty_factor or lower the punch speed"

    def __init__(self, model: CompactionModel, options: ExplicitOptions) -> None:
        self.model = model
        self.options = options
        self.max_steps = options.max_steps
        self.penetration_warning = options.penetration_warning
        self.setup = ExplicitSetup(model, options)

    def initial_state(self) -> SolverState:
        """Virgin state at rest at t = 0 (see :func:`initial_explicit_state`)."""
        return initial_explicit_state(self.model, self.options)

    def begin(self, state: SolverState, program: LoadingProgram, log: RunLog) -> None:
        """Refuse a run that cannot be quasi-static (when it claims to be); energy floors."""
        model, setup = self.model, self.setup
        if self.options.quasi_static:
            check_quasi_static(model, setup, program)
        self.floor = _balance_floor(model, setup, program.speed)
        self.elastic_floor = _balance_floor(model, setup, 0.0)
        travel = min(program.target_displacement, model.initial_height)
        self.judge_from = KINETIC_RATIO_FROM_TRAVEL * travel
        try:
            dt, _ = setup.time_step(model, state.nodes, self.options)
        except TimeStepError:  # the first step reports it
            return
        chatter = arctan_chatter_pressure(model, setup.mass, dt)
        if chatter is not None and chatter < CHATTER_PRESSURE_SCALE:
            log.warn(
                f"arctan friction in explicit steps of {dt:.3g} s reverses its traction every "
                f"step wherever the contact pressure exceeds {chatter:.3g} MPa (its viscous "
                "slope is then above what a step integrates); the compact may turn and P drift "
                '(benchmarks/bench_friction_chatter.py): use [contact] friction_law = "auto" or '
                '"stick_slip"',
                "friction",
            )

    def advance(self, state: SolverState, stage: Stage, log: RunLog) -> Step:
        """One step at the current stable step (updated every stable_step_every steps), the
        last load step shortened to the target travel; StepFailure on a refused time step, an
        inverted element or a broken energy balance."""
        model, options, setup = self.model, self.options, self.setup
        if state.step % options.stable_step_every == 0 or state.time_step == 0.0:
            try:
                state.time_step, _ = setup.time_step(model, state.nodes, options)
            except TimeStepError as error:
                raise StepFailure(f"explicit step {state.step}: {error}", state) from error
        before = state.shallow_copy()
        try:
            dt = _last_load_step(state, stage, state.time_step)
            contacts = _step(model, setup, options, stage, state, dt)
            _check_energy(state, options, self.floor)
        except ElementInversionError as error:
            body = int(model.mesh.element_body[error.element])
            raise StepFailure(
                f"explicit step {state.step + 1}: element {error.element} of particle {body} "
                f"inverted ({error}); lower safety_factor, raise hourglass_coefficient or "
                "bulk_viscosity_linear, lower the punch speed or refine the mesh",
                before,
            ) from error
        except CompactionError as error:
            raise StepFailure(str(error), before) from error
        return Step(contacts, stage.reached(state.time, state.travel), 0, state.time_step)

    def stage_changed(self, state: SolverState) -> None:
        """Nothing carries over between stages but the state itself."""

    def monitor(self, state: SolverState, log: RunLog) -> None:
        """Kinetic / internal energy, once the punch has done KINETIC_RATIO_FROM_TRAVEL of its
        travel: its largest value, and a warning above kinetic_ratio_limit."""
        if state.travel >= self.judge_from and state.energy.internal > 0.0:
            ratio = state.energy.kinetic / state.energy.internal
            log.stats.max_kinetic_ratio = max(log.stats.max_kinetic_ratio, ratio)
            limit = self.options.kinetic_ratio_limit
            if ratio > limit:
                log.warn(
                    f"kinetic / internal energy {ratio:.3f} above {limit} (step {state.step}): "
                    "the run is not quasi-static; lower the punch speed or the mass scaling",
                    "quasi-static",
                )

    def stage_done(self, state: SolverState, finished: str, log: RunLog) -> None:
        """At the end of the loading of a quasi-static run: fail if the kinetic energy is too
        large a share of the stored energy (:func:`check_end_of_loading`)."""
        if self.options.quasi_static and finished == LOAD:
            check_end_of_loading(state, self.options, self.elastic_floor)

    def summary(self, state: SolverState, log: RunLog) -> dict[str, dict]:
        """Time step, added mass, hourglass energy and the quasi-static verdict."""
        energy = state.energy
        hourglass = float(state.hourglass_work.sum())
        return {
            "statistics": {
                "time_step_s": state.time_step,
                "added_mass_fraction": self.setup.added_mass_fraction,
                "quasi_static": log.stats.max_kinetic_ratio <= self.options.kinetic_ratio_limit,
            },
            "energies": {
                "hourglass": hourglass,
                "hourglass_to_internal": (
                    hourglass / energy.internal if energy.internal > 0.0 else 0.0
                ),
            },
        }
