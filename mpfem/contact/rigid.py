"""Rigid analytic planes: die walls and punches.

A plane is a point and a unit normal pointing into the cavity (towards the particles); the gap
of a node x is g = (x - point) . normal. The die of :mod:`packings.model` spans [0, W] along x
and [0, h] vertically: left wall x = 0, right wall x = W, bottom punch y = 0, top punch y = h(t).
The punches move along their normals only, so a plane has no tangential velocity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpfem.contact.settings import ContactParameterError

# names of the die planes, in the order die_planes returns them
DIE_PLANE_NAMES = ("left_wall", "right_wall", "bottom_punch", "top_punch")


@dataclass(frozen=True, eq=False)
class RigidPlane:
    """A rigid plane (2D: a line).

    Parameters
    ----------
    name : str
        Label used in reports (e.g. "top_punch").
    point : (dim,) array
        A point on the plane, mm.
    normal : (dim,) array
        Normal pointing towards the bodies; normalised on construction.
    """

    name: str
    point: np.ndarray
    normal: np.ndarray

    def __post_init__(self) -> None:
        point = np.array(self.point, dtype=float).ravel()
        normal = np.array(self.normal, dtype=float).ravel()
        length = float(np.linalg.norm(normal))
        if point.shape != normal.shape or not np.all(np.isfinite(point)):
            raise ContactParameterError(f"plane {self.name!r}: point and normal must match")
        if not (np.isfinite(length) and length > 0.0):
            raise ContactParameterError(f"plane {self.name!r}: normal must be a non-zero vector")
        point.setflags(write=False)
        normal = normal / length
        normal.setflags(write=False)
        object.__setattr__(self, "point", point)
        object.__setattr__(self, "normal", normal)


def die_planes(width: float, height: float, bottom: float = 0.0) -> tuple[RigidPlane, ...]:
    """The four planes of a 2D die: walls at x = 0 and x = width, punches at y = bottom, height.

    Parameters
    ----------
    width : float
        Die width W, mm, > 0.
    height : float
        Current top punch position h(t), mm, > bottom.
    bottom : float
        Bottom punch position, mm.

    Returns
    -------
    (left_wall, right_wall, bottom_punch, top_punch), names as in DIE_PLANE_NAMES.
    """
    if not (np.isfinite(width) and width > 0.0):
        raise ContactParameterError(f"die width must be positive, got {width!r}")
    if not (np.isfinite(height) and np.isfinite(bottom) and height > bottom):
        raise ContactParameterError(f"top punch at {height!r} must lie above bottom {bottom!r}")
    return (
        RigidPlane("left_wall", (0.0, 0.0), (1.0, 0.0)),
        RigidPlane("right_wall", (width, 0.0), (-1.0, 0.0)),
        RigidPlane("bottom_punch", (0.0, bottom), (0.0, 1.0)),
        RigidPlane("top_punch", (0.0, height), (0.0, -1.0)),
    )


def pack_planes(planes: tuple[RigidPlane, ...] | list[RigidPlane], dim: int) -> np.ndarray:
    """Planes as a (n_planes, 2 dim) array [point, normal] for the kernels."""
    packed = np.zeros((len(planes), 2 * dim))
    for i, plane in enumerate(planes):
        if not isinstance(plane, RigidPlane) or plane.point.size != dim:
            raise ContactParameterError(f"planes[{i}] is not a {dim}D RigidPlane")
        packed[i, :dim] = plane.point
        packed[i, dim:] = plane.normal
    return packed
