"""A scene and its packing turned into arrays: mesh, material parameters, masses, contact.

The die spans x in [0, W]; the bottom punch is fixed at y = 0 and the top punch at y = h(t).
Particle pairs go through :func:`mpfem.contact.contact_forces` (no planes), the die walls (wall
friction) and the punches (particle friction, as cu-packings-2d prescribes for the
particle-punch interface) through :mod:`mpfem.compaction.plane_contact`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpfem.compaction.plane_contact import PlaneContact, plane_forces
from mpfem.contact import (
    ArctanCoulomb,
    AugmentedLagrangianNormal,
    ContactBoundary,
    ContactSettings,
    ContactState,
    Frictionless,
    PenaltyCoulomb,
    PenaltyNormal,
    contact_boundary,
    tributary_lengths,
)
from mpfem.contact.assemble import check_nodes, check_time_increment, unchecked_contact_forces
from mpfem.contact.settings import ContactParameterError
from mpfem.element.mass import GRAM_PER_CUBIC_CENTIMETRE, lumped_mass
from mpfem.mesh import MultiBodyMesh, mesh_packing
from mpfem.scene import ContactSpec, Scene, SceneError

# the particle pairs' contact has no planes (walls and punches go through plane_forces)
NO_PLANES = np.zeros((0, 4))
# Contact depth limit (master edge lengths; the contact default is 1). Penetrations stay near
# 1e-3 element sizes, and the search radius (1 + depth_limit) edge lengths keeps far slaves out:
# on flattened, non-convex particle faces the smoothed-normal projection of a slave about one
# edge away can have no real root, and the narrow phase then accepts a NaN projection.
SEARCH_DEPTH_LIMIT = 0.25
# Punch speeds (mm/s) of scenes that give none. Implicit: the speed sets only the arctan slip
# velocity (1% of it) and the strain rate of rate-dependent laws, so the long-standing 10 mm/s
# stays (results unchanged). Explicit: the speed sets the number of steps (travel / (speed x
# step)); 10 mm/s made a 2 x 2 Cu run take 584,000 steps in 24 minutes and reach rho 0.787 of
# 0.97. 2000 mm/s is quasi-static by the charts: the achiral 4-disc column cell (fineness 10,
# no mass scaling) pressed at 1000 / 2000 / 4000 mm/s stays within 0.6 / 0.7 / 1.1% of the
# implicit P at rho 0.80-0.95 (benchmarks/bench_disc_rotation.py --achiral), and the 2 x 2 Cu
# scene of tests/test_compaction_stability.py keeps kinetic / internal energy at 0.0016 there.
IMPLICIT_PUNCH_SPEED = 10.0
EXPLICIT_PUNCH_SPEED = 2000.0


@dataclass(frozen=True, eq=False)
class CompactionModel:
    """Everything a solver needs about the compact, fixed for the whole run.

    Attributes
    ----------
    mesh : the multi-body mesh (initial coordinates, mm).
    params : (m, 9) packed material law per element.
    element_density : (m,) mass density, tonne/mm^3 (1 g/cm^3 where the scene gives none).
    has_density : whether every material of the scene gives its density.
    node_mass : (n,) lumped nodal mass, tonne per mm thickness.
    boundary : contact boundary of the mesh.
    settings : contact settings (normal law, particle and wall friction).
    punch_friction : packed friction law of the punch faces ([contact] punch_friction, by
        default the particle friction).
    width : die width W, mm.
    initial_height : cavity height h0 at the start, mm.
    solid_area : initial meshed particle area, mm^2 (per unit thickness).
    disc_area : exact area sum(pi R^2) of the discs, mm^2 (the polygonal mesh has less).
    nominal_speed : punch speed of the loading (or mean speed of the curve), mm/s.
    symmetry_nodes : (p,) nodes on the cut faces of half discs on mirror walls: their x
        displacement is held at zero (the symmetry condition of the mirror plane; the reaction
        there is not part of the wall force).
    """

    mesh: MultiBodyMesh
    params: np.ndarray
    element_density: np.ndarray
    has_density: bool
    node_mass: np.ndarray
    boundary: ContactBoundary
    settings: ContactSettings
    punch_friction: np.ndarray
    width: float
    initial_height: float
    solid_area: float
    disc_area: float
    nominal_speed: float
    symmetry_nodes: np.ndarray

    @property
    def symmetry_dofs(self) -> np.ndarray:
        """x dofs (p,) of the symmetry nodes, held at zero displacement."""
        return 2 * self.symmetry_nodes

    @property
    def n_dofs(self) -> int:
        """Number of degrees of freedom (2 per node)."""
        return 2 * self.mesh.n_nodes

    @property
    def wall_planes(self) -> np.ndarray:
        """Packed (2, 4) die walls x = 0 and x = W, normals inwards (the rows that
        ``pack_planes`` makes of the RigidPlanes "left_wall" and "right_wall", built directly:
        the solvers ask for them every step and their unit normals need no validation)."""
        return np.array([[0.0, 0.0, 1.0, 0.0], [float(self.width), 0.0, -1.0, 0.0]])

    @property
    def largest_modulus(self) -> float:
        """Largest Young's modulus of the materials, MPa."""
        return float(self.params[:, 1].max())

    def punch_planes(self, height: float) -> np.ndarray:
        """Packed (2, 4) punches: bottom at y = 0 and top at y = height (mm), normals inwards
        (as ``pack_planes`` packs the RigidPlanes "bottom_punch" and "top_punch", built
        directly: the solvers ask for them every step)."""
        if not math.isfinite(height):
            raise ContactParameterError("plane 'top_punch': point and normal must match")
        return np.array([[0.0, 0.0, 0.0, 1.0], [0.0, float(height), 0.0, -1.0]])


def nominal_speed(scene: Scene) -> float:
    """Punch speed of the scene (mm/s): punch_speed, the mean speed of its curve, or, where the
    scene gives neither, the default of its solver (IMPLICIT_PUNCH_SPEED or
    EXPLICIT_PUNCH_SPEED)."""
    curve = scene.loading.displacement_curve
    if curve:
        duration, travel = curve[-1][0], max(d for _, d in curve)
        if not (duration > 0.0 and travel > 0.0):
            raise SceneError("[loading] displacement_curve must move the punch down (d > 0)")
        return travel / duration
    if scene.loading.punch_speed is not None:
        return scene.loading.punch_speed
    return EXPLICIT_PUNCH_SPEED if scene.solver.kind == "explicit" else IMPLICIT_PUNCH_SPEED


def contact_settings(spec: ContactSpec, speed: float) -> tuple[ContactSettings, np.ndarray]:
    """Contact settings and the packed punch friction law of a scene's [contact] table."""

    def friction(mu: float):
        if mu == 0.0:
            return Frictionless()
        if spec.friction_law == "stick_slip":
            return PenaltyCoulomb(mu)
        if spec.slip_velocity > 0.0:
            return ArctanCoulomb(mu, spec.slip_velocity)
        return ArctanCoulomb.for_punch_speed(mu, speed)

    normal_cls = AugmentedLagrangianNormal if spec.augmented_lagrangian else PenaltyNormal
    settings = ContactSettings(
        normal=normal_cls(stiffness_factor=spec.penalty_factor),
        particle_friction=friction(spec.friction),
        wall_friction=friction(spec.wall_friction),
        depth_limit=SEARCH_DEPTH_LIMIT,
    )
    if spec.punch_friction is None:
        return settings, settings.particle_friction.pack()
    return settings, friction(spec.punch_friction).pack()


def build_model(scene: Scene, packing) -> CompactionModel:
    """Mesh the packing and gather materials, masses and contact data of the scene."""
    if packing.dim != 2:
        raise SceneError("only 2D packings can be compacted so far")
    mesh = mesh_packing(
        packing, fineness=scene.mesh.fineness, kind=scene.mesh.kind, rotation=scene.mesh.rotation
    )
    missing = [label for label in mesh.materials if label not in scene.materials]
    if missing:
        raise SceneError(
            f"the packing uses material(s) {', '.join(map(repr, missing))} that [materials] "
            "does not define"
        )
    specs = [scene.materials[label] for label in mesh.materials]
    params = np.stack([spec.law.pack() for spec in specs])[mesh.element_material]
    has_density = all(spec.density is not None for spec in specs)
    density = np.array([spec.density or 1.0 for spec in specs]) * GRAM_PER_CUBIC_CENTIMETRE
    element_density = density[mesh.element_material]
    speed = nominal_speed(scene)
    if packing.die.mirror_walls and scene.contact.wall_friction != 0.0:
        raise SceneError(
            "the packing's die walls are mirror planes (die.mirror_walls), which carry no "
            f"shear: set [contact] wall_friction = 0 (it is {scene.contact.wall_friction:g})"
        )
    settings, punch_friction = contact_settings(scene.contact, speed)
    return CompactionModel(
        mesh=mesh,
        params=np.ascontiguousarray(params),
        element_density=element_density,
        has_density=has_density,
        node_mass=lumped_mass(mesh.nodes, mesh.elements, element_density),
        boundary=contact_boundary(mesh, [spec.law for spec in specs]),
        settings=settings,
        punch_friction=punch_friction,
        width=float(packing.die.width),
        initial_height=float(packing.die.height),
        solid_area=float(mesh.element_areas().sum()),
        disc_area=float(mesh.body_reference_measures().sum()),
        nominal_speed=speed,
        symmetry_nodes=mesh.cut_face_nodes(),
    )


@dataclass(frozen=True, eq=False)
class ContactStates:
    """Contact history: particle pairs (ContactState without planes) and, per slave, the
    multipliers and tangential tractions (n_slaves, 2) of the walls [left, right] and of the
    punches [bottom, top]."""

    particles: ContactState
    wall_multiplier: np.ndarray
    wall_traction: np.ndarray
    punch_multiplier: np.ndarray
    punch_traction: np.ndarray

    @classmethod
    def initial(cls, n_slaves: int) -> ContactStates:
        """No history."""
        zeros = np.zeros((n_slaves, 2))
        return cls(
            ContactState.initial(n_slaves, 0), zeros, zeros.copy(), zeros.copy(), zeros.copy()
        )

    def with_multipliers(self, contacts: Contacts) -> ContactStates:
        """The same tractions with every multiplier set to the pressures of ``contacts``."""
        return ContactStates(
            self.particles.with_multipliers(contacts.particle_result),
            contacts.wall_result.pressure.copy(),
            self.wall_traction,
            contacts.punch_result.pressure.copy(),
            self.punch_traction,
        )


@dataclass(frozen=True, eq=False)
class Contacts:
    """All contact forces in one configuration.

    Attributes
    ----------
    force : (n_nodes, 2) contact force on the nodes, N/mm.
    rows, cols, values : COO tangent -d force / d x (empty without tangent).
    top_force, bottom_force : vertical force of the compact on the top punch (upwards) and on
        the bottom punch (downwards), N/mm, >= 0 in compression.
    wall_force : mean normal force on the two die walls, N/mm.
    wall_friction_force : total vertical force of the compact on the walls, N/mm.
    max_penetration_fraction, penalty_energy : over all contacts.
    particle_result : ContactResult of the particle pairs.
    wall_result, punch_result : PlaneContact of the walls and of the punches.
    states_n : the contact history the evaluation started from.
    """

    force: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    values: np.ndarray
    top_force: float
    bottom_force: float
    wall_force: float
    wall_friction_force: float
    max_penetration_fraction: float
    penalty_energy: float
    particle_result: object
    wall_result: PlaneContact
    punch_result: PlaneContact
    states_n: ContactStates

    def next_states(self, augmented: bool) -> ContactStates:
        """History for the next increment: tractions become the history; the multipliers become
        the pressures (augmented Lagrangian) or stay as they were (pure penalty: zero)."""
        states = self.with_multipliers_if(augmented)
        return ContactStates(
            self.particle_result.next_state(),
            states.wall_multiplier,
            self.wall_result.traction.copy(),
            states.punch_multiplier,
            self.punch_result.traction.copy(),
        )

    def with_multipliers_if(self, augmented: bool) -> ContactStates:
        """states_n with multipliers updated from this evaluation when ``augmented``."""
        return self.states_n.with_multipliers(self) if augmented else self.states_n


def evaluate_contacts(
    model: CompactionModel,
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    height: float,
    states: ContactStates,
    dt: float,
    tangent: bool,
) -> Contacts:
    """Contact forces of walls, punches and particles with the top punch at ``height`` (mm)."""
    boundary = model.boundary
    # validated once here (tributary_lengths checks nodes_n); the particle contact then takes
    # the fast path, which computes the same numbers
    lengths = tributary_lengths(boundary, nodes_n)
    nodes_n = np.ascontiguousarray(nodes_n, dtype=np.float64)
    nodes = check_nodes(boundary, nodes, "nodes")
    check_time_increment(dt)
    particles = unchecked_contact_forces(
        boundary, nodes, nodes_n, NO_PLANES, lengths, model.settings, states.particles, dt,
        tangent,
    )  # fmt: skip
    slaves = boundary.slave_nodes
    modulus = boundary.body_modulus[boundary.segment_body]
    normal = model.settings.normal.pack()
    walls = plane_forces(
        nodes, nodes_n, slaves, lengths, modulus, model.wall_planes, normal,
        model.settings.wall_friction.pack(), dt, states.wall_multiplier, states.wall_traction,
        tangent,
    )  # fmt: skip
    punches = plane_forces(
        nodes, nodes_n, slaves, lengths, modulus, model.punch_planes(height), normal,
        model.punch_friction, dt, states.punch_multiplier, states.punch_traction, tangent,
    )  # fmt: skip
    parts = (particles, walls, punches)
    return Contacts(
        force=particles.force + walls.force + punches.force,
        rows=np.concatenate([part.rows for part in parts]),
        cols=np.concatenate([part.cols for part in parts]),
        values=np.concatenate([part.values for part in parts]),
        top_force=float(punches.reactions[1, 1]),
        bottom_force=float(-punches.reactions[0, 1]),
        wall_force=0.5 * float(walls.reactions[1, 0] - walls.reactions[0, 0]),
        wall_friction_force=float(walls.reactions[:, 1].sum()),
        max_penetration_fraction=max(part.max_penetration_fraction for part in parts),
        penalty_energy=sum(part.penalty_energy for part in parts),
        particle_result=particles,
        wall_result=walls,
        punch_result=punches,
        states_n=states,
    )
