"""Plane-strain finite-strain quadrilateral elements (updated Lagrangian)."""

from mpfem.element.quad_fbar import QuadResult, QuadState, fbar_quad_forces, fbar_quad_kernel
from mpfem.element.quad_onepoint import OnePointState, onepoint_quad_forces, onepoint_quad_kernel
from mpfem.element.shape import ElementInversionError, element_dofs

__all__ = [
    "ElementInversionError",
    "OnePointState",
    "QuadResult",
    "QuadState",
    "element_dofs",
    "fbar_quad_forces",
    "fbar_quad_kernel",
    "onepoint_quad_forces",
    "onepoint_quad_kernel",
]
