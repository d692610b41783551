"""Contact: node-to-segment between deformable bodies (two-pass, 2D) and node-to-plane against
rigid analytic planes (2D and 3D), all in one call of :func:`contact_forces`.

Composed of separate parts: surface (slave nodes, master facets of one facet type, adjacency,
bodies), geometry (facet types and their projection kernels; a new facet goes into
``geometry.FACET_TYPES``), rigid planes (the die's named planes, each with its friction law and
surface pair), search (cell-grid broad phase, projection narrow phase), normal law (penalty,
augmented Lagrangian), friction law (arctan-regularised Coulomb, penalty stick / slip),
assembly (forces and complex-step consistent tangent in COO form), and the smooth 2D contact
(``ContactSettings.surface = "smooth"``, :mod:`mpfem.contact.smooth`: Gauss points of every
slave segment on C1 Catmull-Rom curves against the master curves and the planes, with
work-conjugate friction).
"""

from mpfem.contact.assemble import contact_forces, tributary_lengths, tributary_measures
from mpfem.contact.boundary import (
    ContactSurface,
    body_areas,
    contact_boundary,
    quadrilateral_surface,
    segment_surface,
)
from mpfem.contact.geometry import FACET_TYPES, FacetType
from mpfem.contact.rigid import (
    DIE_PLANE_NAMES,
    DIE_PLANE_NAMES_3D,
    PUNCH_PAIR,
    WALL_PAIR,
    PackedPlanes,
    RigidPlane,
    die_planes,
    pack_plane_set,
)
from mpfem.contact.search import body_boxes, candidate_pairs, find_masters
from mpfem.contact.settings import (
    DEFAULT_PENALTY_FACTOR,
    DEFAULT_SLIDING_VELOCITY,
    DEFAULT_SLIDING_VELOCITY_FRACTION,
    ArctanCoulomb,
    AugmentedLagrangianNormal,
    ContactParameterError,
    ContactSettings,
    Frictionless,
    PenaltyCoulomb,
    PenaltyNormal,
)
from mpfem.contact.state import ContactResult, ContactState

__all__ = [
    "DEFAULT_PENALTY_FACTOR",
    "DEFAULT_SLIDING_VELOCITY",
    "DEFAULT_SLIDING_VELOCITY_FRACTION",
    "DIE_PLANE_NAMES",
    "DIE_PLANE_NAMES_3D",
    "FACET_TYPES",
    "PUNCH_PAIR",
    "WALL_PAIR",
    "ArctanCoulomb",
    "AugmentedLagrangianNormal",
    "ContactParameterError",
    "ContactResult",
    "ContactSettings",
    "ContactState",
    "ContactSurface",
    "FacetType",
    "Frictionless",
    "PackedPlanes",
    "PenaltyCoulomb",
    "PenaltyNormal",
    "RigidPlane",
    "body_areas",
    "body_boxes",
    "candidate_pairs",
    "contact_boundary",
    "contact_forces",
    "die_planes",
    "find_masters",
    "pack_plane_set",
    "quadrilateral_surface",
    "segment_surface",
    "tributary_lengths",
    "tributary_measures",
]
