"""Contact: node-to-segment between deformable bodies (two-pass) and rigid analytic planes.

Composed of separate parts: geometry (smoothed normals, projection), search (cell-grid broad
phase, projection narrow phase), normal law (penalty, augmented Lagrangian), friction law
(arctan-regularised Coulomb, penalty stick / slip), assembly (forces and complex-step consistent
tangent in COO form).
"""

from mpfem.contact.assemble import contact_forces, tributary_lengths
from mpfem.contact.boundary import ContactBoundary, contact_boundary
from mpfem.contact.normal import uzawa_solve
from mpfem.contact.rigid import DIE_PLANE_NAMES, RigidPlane, die_planes
from mpfem.contact.search import body_boxes, candidate_pairs, find_contacts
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
    "ArctanCoulomb",
    "AugmentedLagrangianNormal",
    "ContactBoundary",
    "ContactParameterError",
    "ContactResult",
    "ContactSettings",
    "ContactState",
    "Frictionless",
    "PenaltyCoulomb",
    "PenaltyNormal",
    "RigidPlane",
    "body_boxes",
    "candidate_pairs",
    "contact_boundary",
    "contact_forces",
    "die_planes",
    "find_contacts",
    "tributary_lengths",
    "uzawa_solve",
]
