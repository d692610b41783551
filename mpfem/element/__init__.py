"""Finite-strain displacement elements (updated Lagrangian): descriptors and kernels.

``types`` holds the element descriptors (QUAD4, HEX8), ``measures`` the cell areas/volumes,
``mass`` the lumped masses; the kernels are ``quad_fbar`` (plane-strain F-bar Q4),
``quad_onepoint`` (explicit one-point Q4) and ``hex_fbar`` (F-bar Hex8).
"""

from mpfem.element.hex_fbar import HexResult, HexState, fbar_hex_forces, fbar_hex_kernel
from mpfem.element.measures import element_measures
from mpfem.element.quad_fbar import QuadResult, QuadState, fbar_quad_forces, fbar_quad_kernel
from mpfem.element.quad_onepoint import OnePointState, onepoint_quad_forces, onepoint_quad_kernel
from mpfem.element.shape import ElementInversionError, element_dofs
from mpfem.element.types import HEX8, QUAD4, ElementType, element_type_of

__all__ = [
    "HEX8",
    "QUAD4",
    "ElementInversionError",
    "ElementType",
    "HexResult",
    "HexState",
    "OnePointState",
    "QuadResult",
    "QuadState",
    "element_dofs",
    "element_measures",
    "element_type_of",
    "fbar_hex_forces",
    "fbar_hex_kernel",
    "fbar_quad_forces",
    "fbar_quad_kernel",
    "onepoint_quad_forces",
    "onepoint_quad_kernel",
]
