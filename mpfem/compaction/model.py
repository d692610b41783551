"""A scene and its packing turned into arrays: mesh, material parameters, masses, contact.

The die spans x in [0, W]; the bottom punch is fixed at y = 0 and the top punch at y = h(t).
Particles, die walls and punches go through one call of the contact package
(:func:`mpfem.compaction.die_contact.evaluate_contacts`), each surface pair with its friction
law from the scene's [contact] table: particle-particle ``friction``, particle-wall
``wall_friction``, particle-punch ``punch_friction`` (default: ``friction``, as cu-packings-2d
prescribes for the particle-punch interface). The die's planes are its named planes
(:data:`mpfem.contact.DIE_PLANE_NAMES`, left_wall, right_wall, bottom_punch, top_punch), and
the contact history is one :class:`mpfem.contact.ContactState` with a column per plane in
that order.

A 3D single body (:func:`solid_model`: a brick of Hex8 elements) is the same model with
``element`` HEX8: pressed along z between the bottom punch z = 0 and the top punch z = h(t), no
side walls (its lateral faces are free), its rigid-body motion in x and y held by point
constraints (``symmetry_nodes`` with ``symmetry_axes``), its slaves on a quadrilateral contact
surface (node-to-plane contact only: 3D body-body contact is not implemented).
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
    ContactSettings,
    ContactSurface,
    Frictionless,
    PackedPlanes,
    PenaltyCoulomb,
    PenaltyNormal,
    RigidPlane,
    body_areas,
    contact_boundary,
    die_planes,
    quadrilateral_surface,
)
from mpfem.contact.settings import ContactParameterError, FrictionLaw
from mpfem.element.mass import GRAM_PER_CUBIC_CENTIMETRE, lumped_mass
from mpfem.element.measures import element_measures
from mpfem.element.types import HEX8, QUAD4, ElementType, element_type_of
from mpfem.material.flow_stress import youngs_modulus
from mpfem.material.laws import FlowStressLaw
from mpfem.mesh import MultiBodyMesh, mesh_packing
from mpfem.scene import ContactSpec, Scene, SceneError

# a contact evaluation without planes (packed 2D geometry)
NO_PLANES = np.zeros((0, 4))
# the die's planes in DIE_PLANE_NAMES order, and the index of each in the packed die
# surface pair of each die plane: the walls first, then the punches (the order of the sums)
DIE_PAIR_NAMES = (WALL_PAIR, PUNCH_PAIR)
DIE_PAIRS = np.array([0, 0, 1, 1], dtype=np.int64)
# the planes of a die without side walls (the 3D brick): the punches only, one pair
PUNCH_PLANE_NAMES = ("bottom_punch", "top_punch")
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
    node_mass : (n,) lumped nodal mass, tonne per mm thickness (3D: tonne).
    boundary : contact boundary of the mesh.
    settings : contact settings (normal law, particle and wall friction).
    punch_friction : friction law of the punch faces ([contact] punch_friction, by default
        the particle friction).
    width : die width W, mm.
    initial_height : cavity height h0 at the start, mm.
    solid_area : initial meshed particle area, mm^2 (per unit thickness); 3D: volume, mm^3.
    disc_area : exact area sum(pi R^2) of the discs, mm^2 (the polygonal mesh has less); 3D:
        the body's exact volume, mm^3.
    nominal_speed : punch speed of the loading (or mean speed of the curve), mm/s.
    symmetry_nodes : (p,) nodes with one displacement component held at zero: 2D the cut
        faces of half discs on mirror walls, x held (the symmetry condition of the mirror
        plane; the reaction there is not part of the wall force); 3D the brick's point
        constraints.
    element : the element descriptor of the mesh (QUAD4 or QUAD9 for particle meshes, HEX8).
    depth : extent of the punch face along y in 3D, mm (the punch area is width x depth);
        unused in 2D (per mm thickness).
    side_walls : whether the die has side walls (2D particle compacts); without them the
        planes are the two punches only (PUNCH_PLANE_NAMES).
    symmetry_axes : (p,) the held component (0 x, 1 y, 2 z) of each symmetry node; None: x.
    """

    mesh: MultiBodyMesh
    params: np.ndarray
    element_density: np.ndarray
    has_density: bool
    node_mass: np.ndarray
    boundary: ContactSurface
    settings: ContactSettings
    punch_friction: FrictionLaw
    width: float
    initial_height: float
    solid_area: float
    disc_area: float
    nominal_speed: float
    symmetry_nodes: np.ndarray
    element: ElementType = QUAD4
    depth: float = 1.0
    side_walls: bool = True
    symmetry_axes: np.ndarray | None = None

    def __post_init__(self) -> None:
        nodes, elements = self.mesh.nodes, self.mesh.elements
        element = self.element
        if nodes.shape[1] != element.dim or elements.shape[1] != element.nodes_per_element:
            raise ValueError(
                f"the model's element {element.name} takes {element.dim}D nodes and "
                f"{element.nodes_per_element}-node elements; the mesh has {nodes.shape[1]}D "
                f"nodes and {elements.shape[1]}-node elements"
            )
        if element.dim == 3 and self.side_walls:
            raise NotImplementedError(
                "a 3D die with side walls is not implemented: a 3D model is one body between "
                "the two punches (solid_model, side_walls = False)"
            )

    @property
    def dim(self) -> int:
        """Spatial dimension (2 or 3)."""
        return self.element.dim

    @property
    def symmetry_dofs(self) -> np.ndarray:
        """The held dofs (p,) of the symmetry nodes (d node + axis), zero displacement."""
        if self.symmetry_axes is None:
            return 2 * self.symmetry_nodes
        return self.dim * self.symmetry_nodes + self.symmetry_axes

    @property
    def held_components(self) -> np.ndarray:
        """(n_nodes, d) bool: the displacement components held at zero (symmetry_dofs)."""
        held = np.zeros(self.mesh.nodes.shape, dtype=bool)
        axes = 0 if self.symmetry_axes is None else self.symmetry_axes
        held[self.symmetry_nodes, axes] = True
        return held

    @property
    def n_dofs(self) -> int:
        """Number of degrees of freedom (d per node)."""
        return self.dim * self.mesh.n_nodes

    @property
    def punch_area(self) -> float:
        """Area of the punch face, mm^2: 2D the die width W (per mm thickness), 3D
        width x depth. Pressure = punch force / punch_area (MPa)."""
        if self.dim == 2:
            return self.width
        return self.width * self.depth

    @property
    def plane_names(self) -> tuple[str, ...]:
        """Names of the model's rigid planes in the contact state's column order."""
        return DIE_PLANE_NAMES if self.side_walls else PUNCH_PLANE_NAMES

    @property
    def wall_planes(self) -> np.ndarray:
        """2D die: packed (2, 4) die walls x = 0 and x = W, normals inwards (the rows that
        ``pack_planes`` makes of the RigidPlanes "left_wall" and "right_wall", built directly:
        the solvers ask for them every step and their unit normals need no validation)."""
        return np.array([[0.0, 0.0, 1.0, 0.0], [float(self.width), 0.0, -1.0, 0.0]])

    @property
    def largest_modulus(self) -> float:
        """Largest Young's modulus of the materials, MPa."""
        return float(youngs_modulus(self.params).max())

    def punch_planes(self, height: float) -> np.ndarray:
        """2D die: packed (2, 4) punches: bottom at y = 0 and top at y = height (mm), normals
        inwards (as ``pack_planes`` packs the RigidPlanes "bottom_punch" and "top_punch", built
        directly: the solvers ask for them every step)."""
        if not math.isfinite(height):
            raise ContactParameterError("plane 'top_punch': point and normal must match")
        return np.array([[0.0, 0.0, 0.0, 1.0], [0.0, float(height), 0.0, -1.0]])

    @cached_property
    def plane_friction(self) -> np.ndarray:
        """Packed (4, 3) friction laws of the die planes: wall_friction on the walls,
        punch_friction on the punches (DIE_PLANE_NAMES order)."""
        wall, punch = self.settings.plane_friction.pack(), self.punch_friction.pack()
        return np.stack([wall, wall, punch, punch])

    def packed_die(self, height: float) -> PackedPlanes:
        """The die's four planes with the top punch at ``height`` (mm), packed for the contact
        kernels: geometry (4, 4) in DIE_PLANE_NAMES order (the rows of :attr:`wall_planes`
        and :meth:`punch_planes`), each plane's friction law, pairs "wall" (the walls) then
        "punch" (the punches). Built directly: the solvers ask for it every step. Without side
        walls: the two punches normal to the last axis (PUNCH_PLANE_NAMES), pair "punch"."""
        if not math.isfinite(height):
            raise ContactParameterError("plane 'top_punch': point and normal must match")
        if not self.side_walls:
            d = self.dim
            geometry = np.zeros((2, 2 * d))
            geometry[0, 2 * d - 1] = 1.0
            geometry[1, d - 1] = float(height)
            geometry[1, 2 * d - 1] = -1.0
            punch = self.punch_friction.pack()
            friction = np.stack([punch, punch])
            return PackedPlanes(geometry, friction, np.zeros(2, dtype=np.int64), (PUNCH_PAIR,))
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
            wall_friction=self.settings.plane_friction,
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


def contact_settings(
    spec: ContactSpec, speed: float, solver_kind: str = "implicit"
) -> tuple[ContactSettings, FrictionLaw]:
    """Contact settings (normal law, particle-particle and particle-wall friction) and the
    particle-punch friction law of a scene's [contact] table (``speed``: punch speed, mm/s,
    which sets the arctan slip velocity where the scene gives none; ``solver_kind``:
    "implicit" or "explicit", which picks the law of friction_law "auto",
    :meth:`ContactSpec.law_for`)."""
    law = spec.law_for(solver_kind)

    def friction(mu: float):
        if mu == 0.0:
            return Frictionless()
        if law == "stick_slip":
            return PenaltyCoulomb(mu)
        if spec.slip_velocity > 0.0:
            return ArctanCoulomb(mu, spec.slip_velocity)
        return ArctanCoulomb.for_punch_speed(mu, speed)

    normal_cls = AugmentedLagrangianNormal if spec.augmented_lagrangian else PenaltyNormal
    settings = ContactSettings(
        normal=normal_cls(stiffness_factor=spec.penalty_factor),
        particle_friction=friction(spec.friction),
        plane_friction=friction(spec.wall_friction),
        depth_limit=SEARCH_DEPTH_LIMIT,
        surface=spec.surface,
    )
    # ContactSpec gives punch_friction = friction where the scene names none
    return settings, friction(spec.punch_friction)


def build_model(scene: Scene, packing) -> CompactionModel:
    """Mesh the packing and gather materials, masses and contact data of the scene."""
    if packing.dim != 2:
        raise SceneError(
            f"only 2D packings can be compacted so far (this one is {packing.dim}D): 3D "
            "particles need sphere meshes and 3D body-body contact, neither implemented; a "
            "single 3D body is modelled by solid_model"
        )
    mesh = mesh_packing(
        packing,
        fineness=scene.mesh.fineness,
        kind=scene.mesh.kind,
        rotation=scene.mesh.rotation,
        order=scene.mesh.order,
    )
    element = element_type_of(2, mesh.elements.shape[1])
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
    settings, punch_friction = contact_settings(scene.contact, speed, scene.solver.kind)
    boundary = contact_boundary(mesh, [spec.law for spec in specs])
    return CompactionModel(
        mesh=mesh,
        params=np.ascontiguousarray(params),
        element_density=element_density,
        has_density=has_density,
        node_mass=lumped_mass(mesh.nodes, mesh.elements, element_density, element),
        boundary=boundary,
        settings=settings,
        punch_friction=punch_friction,
        width=float(packing.die.width),
        initial_height=float(packing.die.height),
        # the solid is what contact sees: inside the smooth curves, or the meshed polygons
        solid_area=float(
            body_areas(boundary, mesh.nodes).sum()
            if settings.surface == "smooth"
            else mesh.element_areas().sum()
        ),
        disc_area=float(mesh.body_reference_measures().sum()),
        nominal_speed=speed,
        symmetry_nodes=mesh.cut_face_nodes(),
        element=element,
    )


def solid_model(
    mesh: MultiBodyMesh,
    law: FlowStressLaw,
    density: float | None = None,
    speed: float = IMPLICIT_PUNCH_SPEED,
    settings: ContactSettings | None = None,
    punch_friction: FrictionLaw | None = None,
) -> CompactionModel:
    """The model of one 3D body of Hex8 elements pressed along z between two rigid planes.

    The bottom punch is the plane z = 0 (the mesh's lowest node must lie on it), the top punch
    starts on the mesh's highest node (h0 = max z) and moves down; there are no side walls
    (the lateral faces are free: uniaxial stress for a brick). Frictionless punches (the
    default) do not hold the rigid-body motion in x and y: the x displacement of the nodes
    on the plane x = min x and the y displacement of those on y = min y are held at zero,
    the symmetry conditions of a brick in uniaxial stress (the mesh is a quarter of a brick
    twice as wide and deep). The punch area is the extent of the mesh in x times that in y.

    Parameters
    ----------
    mesh : a one-body 3D MultiBodyMesh of Hex8 elements (:func:`mpfem.mesh.brick.brick_mesh`).
    law : the body's material law (:mod:`mpfem.material.laws`), MPa.
    density : g/cm^3 (needed by the explicit stepper); None: 1 g/cm^3 and ``has_density``
        False.
    speed : punch speed of the loading, mm/s.
    settings : contact settings (normal law; wall friction unused); default penalty
        ContactSettings().
    punch_friction : friction of both punches (Frictionless or ArctanCoulomb); default
        Frictionless.
    """
    if mesh.dim != 3 or mesh.elements.shape[1] != HEX8.nodes_per_element:
        raise SceneError(
            f"solid_model takes a 3D mesh of Hex8 elements, got {mesh.dim}D nodes and "
            f"{mesh.elements.shape[1]}-node elements (2D compacts: build_model)"
        )
    if mesh.n_bodies != 1:
        raise NotImplementedError(
            f"3D models hold one body: the mesh has {mesh.n_bodies}, and 3D body-body contact "
            "needs a quadrilateral projection kernel that is not implemented"
        )
    nodes = mesh.nodes
    if nodes[:, 2].min() != 0.0:
        raise SceneError(
            f"the body must rest on the bottom punch z = 0: its lowest node is at "
            f"z = {nodes[:, 2].min():g} mm"
        )
    settings = ContactSettings() if settings is None else settings
    punch_friction = Frictionless() if punch_friction is None else punch_friction
    if density is not None and not (math.isfinite(density) and density > 0.0):
        raise SceneError(f"density must be positive and finite in g/cm^3, got {density!r}")
    params = np.ascontiguousarray(np.tile(law.pack(), (mesh.n_elements, 1)))
    element_density = np.full(mesh.n_elements, (density or 1.0) * GRAM_PER_CUBIC_CENTIMETRE)
    modulus = law.youngs_modulus / (1.0 - law.poisson_ratio**2)
    boundary = quadrilateral_surface(
        mesh.n_nodes, mesh.boundary_segments, mesh.segment_body, np.array([modulus])
    )
    x_face = np.flatnonzero(nodes[:, 0] == nodes[:, 0].min())
    y_face = np.flatnonzero(nodes[:, 1] == nodes[:, 1].min())
    held = np.concatenate([3 * x_face, 3 * y_face + 1])
    held.sort()
    volume = float(element_measures(HEX8, nodes, mesh.elements).sum())
    return CompactionModel(
        mesh=mesh,
        params=params,
        element_density=element_density,
        has_density=density is not None,
        node_mass=lumped_mass(nodes, mesh.elements, element_density, HEX8),
        boundary=boundary,
        settings=settings,
        punch_friction=punch_friction,
        width=float(np.ptp(nodes[:, 0])),
        initial_height=float(nodes[:, 2].max()),
        solid_area=volume,
        disc_area=volume,
        nominal_speed=float(speed),
        symmetry_nodes=held // 3,
        element=HEX8,
        depth=float(np.ptp(nodes[:, 1])),
        side_walls=False,
        symmetry_axes=held % 3,
    )
