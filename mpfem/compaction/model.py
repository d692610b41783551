"""A scene and its packing turned into arrays: mesh, material parameters, masses, contact.

The die spans x in [0, W]; the bottom punch is fixed at y = 0 and the top punch at y = h(t).
Particles, die walls and punches go through one call of the contact package
(:func:`mpfem.contact.assemble.unchecked_contact_forces`), each surface pair with its friction
law from the scene's [contact] table: particle-particle ``friction``, particle-wall
``wall_friction``, particle-punch ``punch_friction`` (default: ``friction``, as cu-packings-2d
prescribes for the particle-punch interface). The die's planes are its named planes
(:data:`mpfem.contact.DIE_PLANE_NAMES`, left_wall, right_wall, bottom_punch, top_punch), and
the contact history is one :class:`mpfem.contact.ContactState` with a column per plane in
that order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from mpfem.contact import (
    DIE_PLANE_NAMES,
    PUNCH_PAIR,
    WALL_PAIR,
    ArctanCoulomb,
    AugmentedLagrangianNormal,
    ContactBoundary,
    ContactResult,
    ContactSettings,
    ContactState,
    Frictionless,
    PackedPlanes,
    PenaltyCoulomb,
    PenaltyNormal,
    RigidPlane,
    contact_boundary,
    die_planes,
    tributary_lengths,
)
from mpfem.contact.assemble import check_nodes, check_time_increment, unchecked_contact_forces
from mpfem.contact.settings import ContactParameterError, FrictionLaw
from mpfem.element.mass import GRAM_PER_CUBIC_CENTIMETRE, lumped_mass
from mpfem.mesh import MultiBodyMesh, mesh_packing
from mpfem.scene import ContactSpec, Scene, SceneError

# a contact evaluation without planes (packed 2D geometry)
NO_PLANES = np.zeros((0, 4))
# the die's planes in DIE_PLANE_NAMES order, and the index of each in the packed die
LEFT_WALL, RIGHT_WALL, BOTTOM_PUNCH, TOP_PUNCH = range(4)
# surface pair of each die plane: the walls first, then the punches (the order of the sums)
DIE_PAIR_NAMES = (WALL_PAIR, PUNCH_PAIR)
DIE_PAIRS = np.array([0, 0, 1, 1], dtype=np.int64)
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
    punch_friction : friction law of the punch faces ([contact] punch_friction, by default
        the particle friction).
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
    punch_friction: FrictionLaw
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

    @cached_property
    def plane_friction(self) -> np.ndarray:
        """Packed (4, 3) friction laws of the die planes: wall_friction on the walls,
        punch_friction on the punches (DIE_PLANE_NAMES order)."""
        wall, punch = self.settings.wall_friction.pack(), self.punch_friction.pack()
        return np.stack([wall, wall, punch, punch])

    def packed_die(self, height: float) -> PackedPlanes:
        """The die's four planes with the top punch at ``height`` (mm), packed for the contact
        kernels: geometry (4, 4) in DIE_PLANE_NAMES order (the rows of :attr:`wall_planes`
        and :meth:`punch_planes`), each plane's friction law, pairs "wall" (the walls) then
        "punch" (the punches). Built directly: the solvers ask for it every step."""
        if not math.isfinite(height):
            raise ContactParameterError("plane 'top_punch': point and normal must match")
        geometry = np.array(
            [
                [0.0, 0.0, 1.0, 0.0],
                [float(self.width), 0.0, -1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
                [0.0, float(height), 0.0, -1.0],
            ]
        )
        return PackedPlanes(geometry, self.plane_friction, DIE_PAIRS, DIE_PAIR_NAMES)

    def die_planes(self, height: float) -> tuple[RigidPlane, ...]:
        """The die's named RigidPlanes with their friction laws (top punch at ``height``, mm);
        :meth:`packed_die` is the same die packed."""
        return die_planes(
            self.width,
            height,
            wall_friction=self.settings.wall_friction,
            punch_friction=self.punch_friction,
        )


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


def contact_settings(spec: ContactSpec, speed: float) -> tuple[ContactSettings, FrictionLaw]:
    """Contact settings (normal law, particle-particle and particle-wall friction) and the
    particle-punch friction law of a scene's [contact] table (``speed``: punch speed, mm/s,
    which sets the arctan slip velocity where the scene gives none)."""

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
        return settings, settings.particle_friction
    return settings, friction(spec.punch_friction)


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


# the compaction's contact history is the contact package's state, one column per die plane
# (increment.py still imports this name)
ContactStates = ContactState


def initial_contact_state(model: CompactionModel) -> ContactState:
    """No contact history: a state for the model's slaves and the four die planes."""
    return ContactState.initial(model.boundary.n_segments, len(DIE_PLANE_NAMES))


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
    result : the ContactResult of particles and die planes (planes in DIE_PLANE_NAMES order).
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
    result: ContactResult

    @property
    def states_n(self) -> ContactState:
        """The contact history the evaluation started from."""
        return self.result.state_n

    @property
    def body_pressure(self) -> np.ndarray:
        """(n_slaves,) particle contact pressure, MPa (read by ContactState.with_multipliers)."""
        return self.result.body_pressure

    @property
    def plane_pressure(self) -> np.ndarray:
        """(n_slaves, 4) die plane pressures, MPa (read by ContactState.with_multipliers)."""
        return self.result.plane_pressure

    def next_states(self, augmented: bool) -> ContactState:
        """History for the next increment: tractions become the history; the multipliers become
        the pressures (augmented Lagrangian) or stay as they were (pure penalty: zero)."""
        states = self.with_multipliers_if(augmented)
        return ContactState(
            states.body_multiplier,
            self.result.body_traction.copy(),
            states.plane_multiplier,
            self.result.plane_traction.copy(),
        )

    def with_multipliers_if(self, augmented: bool) -> ContactState:
        """states_n with multipliers updated from this evaluation when ``augmented``."""
        return self.states_n.with_multipliers(self.result) if augmented else self.states_n


def evaluate_contacts(
    model: CompactionModel,
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    height: float,
    states: ContactState,
    dt: float,
    tangent: bool,
) -> Contacts:
    """Contact forces of particles, walls and punches with the top punch at ``height`` (mm).

    ``nodes``, ``nodes_n`` (n, 2) mm: current coordinates and those at the start of the step;
    ``states``: the history at t_n (:func:`initial_contact_state` at the start); ``dt`` (s): the
    step duration; ``tangent``: also build the COO tangent. One contact evaluation serves all
    three surface pairs; forces are summed particles + walls + punches.
    """
    boundary = model.boundary
    # validated once here (tributary_lengths checks nodes_n); the contact then takes the fast
    # path, which computes the same numbers
    lengths = tributary_lengths(boundary, nodes_n)
    nodes_n = np.ascontiguousarray(nodes_n, dtype=np.float64)
    nodes = check_nodes(boundary, nodes, "nodes")
    check_time_increment(dt)
    result = unchecked_contact_forces(
        boundary, nodes, nodes_n, model.packed_die(height), lengths, model.settings, states, dt,
        tangent,
    )  # fmt: skip
    reactions = result.plane_reactions
    return Contacts(
        force=result.force,
        rows=result.rows,
        cols=result.cols,
        values=result.values,
        top_force=float(reactions[TOP_PUNCH, 1]),
        bottom_force=float(-reactions[BOTTOM_PUNCH, 1]),
        wall_force=0.5 * float(reactions[RIGHT_WALL, 0] - reactions[LEFT_WALL, 0]),
        wall_friction_force=float(reactions[[LEFT_WALL, RIGHT_WALL], 1].sum()),
        max_penetration_fraction=result.max_penetration_fraction,
        penalty_energy=result.penalty_energy,
        result=result,
    )
