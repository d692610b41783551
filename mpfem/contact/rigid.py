"""Rigid analytic planes: die walls and punches, each with its own friction law.

A plane is a point and a unit normal pointing into the cavity (towards the bodies); the gap of a
node x is g = (x - point) . normal. The die of :mod:`packings.model` spans [0, W] along x and
[0, h] along y (the pressing direction, in 2D and 3D alike): left wall x = 0, right wall x = W,
bottom punch y = 0, top punch y = h(t); a 3D die also spans [0, D] along z, with the front wall
at z = 0 and the back wall at z = D. The punches move along their normals only, so a plane has
no tangential velocity.

Every plane belongs to a surface pair (``pair``, e.g. "wall" or "punch"): the planes of one pair
share one friction law, and :func:`mpfem.contact.contact_forces` accumulates the forces of each
pair in an array of its own, added to the particle forces in the order the pairs first appear
(so that a die's force is particles + walls + punches, in that order, to the last digit).

Kernels take planes packed as a (n_planes, 2 d) float array, row [point (d), normal (d)],
d = 2 or 3 (:func:`pack_planes`), their friction laws as a (n_planes, 3) array of packed laws
and a (n_planes,) int array of pair indices (:class:`PackedPlanes`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mpfem.contact.settings import (
    _FRICTION_TYPES,
    ContactParameterError,
    FrictionLaw,
    Frictionless,
)

# names of the die planes, in the order die_planes returns them (2D, and 3D)
DIE_PLANE_NAMES = ("left_wall", "right_wall", "bottom_punch", "top_punch")
DIE_PLANE_NAMES_3D = (*DIE_PLANE_NAMES, "front_wall", "back_wall")
# surface pair of each die plane (particle-side wall, particle-punch)
WALL_PAIR = "wall"
PUNCH_PAIR = "punch"
# pair of a plane built without one
DEFAULT_PAIR = "rigid"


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
    friction : FrictionLaw or None
        Friction law between the bodies and this plane; None: the default plane friction
        (``wall_friction``) of the :class:`~mpfem.contact.ContactSettings` it is evaluated
        with.
    pair : str
        Surface pair the plane belongs to; planes of one pair must have the same friction law.
    """

    name: str
    point: np.ndarray
    normal: np.ndarray
    friction: FrictionLaw | None = None
    pair: str = DEFAULT_PAIR

    def __post_init__(self) -> None:
        point = np.array(self.point, dtype=float).ravel()
        normal = np.array(self.normal, dtype=float).ravel()
        length = float(np.linalg.norm(normal))
        if point.shape != normal.shape or not np.all(np.isfinite(point)):
            raise ContactParameterError(f"plane {self.name!r}: point and normal must match")
        if point.size not in (2, 3):
            raise ContactParameterError(
                f"plane {self.name!r}: point and normal must have 2 or 3 components, "
                f"got {point.size}"
            )
        if not (np.isfinite(length) and length > 0.0):
            raise ContactParameterError(f"plane {self.name!r}: normal must be a non-zero vector")
        if self.friction is not None and not isinstance(self.friction, _FRICTION_TYPES):
            raise ContactParameterError(
                f"plane {self.name!r}: friction must be a friction law or None, "
                f"got {self.friction!r}"
            )
        if not isinstance(self.pair, str) or not self.pair:
            raise ContactParameterError(f"plane {self.name!r}: pair must be a non-empty name")
        point.setflags(write=False)
        normal = normal / length
        normal.setflags(write=False)
        object.__setattr__(self, "point", point)
        object.__setattr__(self, "normal", normal)

    @property
    def dim(self) -> int:
        """Dimension of the space the plane lies in (2 or 3)."""
        return self.point.size


def die_planes(
    width: float,
    height: float,
    bottom: float = 0.0,
    *,
    depth: float | None = None,
    wall_friction: FrictionLaw | None = None,
    punch_friction: FrictionLaw | None = None,
) -> tuple[RigidPlane, ...]:
    """The named planes of a die: four in 2D, six in 3D (``depth`` given).

    Parameters
    ----------
    width : float
        Die width W along x, mm, > 0.
    height : float
        Current top punch position h(t) along y, mm, > bottom.
    bottom : float
        Bottom punch position, mm.
    depth : float or None
        3D die: its depth D along z, mm, > 0 (front wall z = 0, back wall z = D); None: 2D.
    wall_friction, punch_friction : FrictionLaw or None
        Friction of the side walls (pair "wall") and of the punches (pair "punch"); None: the
        settings' default plane friction (``ContactSettings.plane_friction``) at evaluation.

    Returns
    -------
    The planes, named and ordered as DIE_PLANE_NAMES (2D) or DIE_PLANE_NAMES_3D (3D).
    """
    if not (np.isfinite(width) and width > 0.0):
        raise ContactParameterError(f"die width must be positive, got {width!r}")
    if not (np.isfinite(height) and np.isfinite(bottom) and height > bottom):
        raise ContactParameterError(f"top punch at {height!r} must lie above bottom {bottom!r}")
    if depth is None:
        points = ((0.0, 0.0), (width, 0.0), (0.0, bottom), (0.0, height))
        normals = ((1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0))
    else:
        if not (np.isfinite(depth) and depth > 0.0):
            raise ContactParameterError(f"die depth must be positive, got {depth!r}")
        points = (
            (0.0, 0.0, 0.0), (width, 0.0, 0.0), (0.0, bottom, 0.0), (0.0, height, 0.0),
            (0.0, 0.0, 0.0), (0.0, 0.0, depth),
        )  # fmt: skip
        normals = (
            (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, -1.0, 0.0),
            (0.0, 0.0, 1.0), (0.0, 0.0, -1.0),
        )  # fmt: skip
    names = DIE_PLANE_NAMES if depth is None else DIE_PLANE_NAMES_3D
    planes = []
    for name, point, normal in zip(names, points, normals, strict=True):
        punch = name.endswith("_punch")
        planes.append(
            RigidPlane(
                name,
                point,
                normal,
                friction=punch_friction if punch else wall_friction,
                pair=PUNCH_PAIR if punch else WALL_PAIR,
            )
        )
    return tuple(planes)


def pack_planes(planes: Sequence[RigidPlane], dim: int) -> np.ndarray:
    """Planes as a (n_planes, 2 dim) array [point, normal] for the kernels."""
    packed = np.zeros((len(planes), 2 * dim))
    for i, plane in enumerate(planes):
        if not isinstance(plane, RigidPlane) or plane.point.size != dim:
            raise ContactParameterError(f"planes[{i}] is not a {dim}D RigidPlane")
        packed[i, :dim] = plane.point
        packed[i, dim:] = plane.normal
    return packed


@dataclass(frozen=True, eq=False)
class PackedPlanes:
    """Planes, their friction laws and surface pairs as the kernels take them.

    Attributes
    ----------
    geometry : (n_planes, 2 d) float, rows [point (mm), unit normal].
    friction : (n_planes, 3) float, the packed friction law of each plane.
    pair : (n_planes,) int, index of each plane's surface pair in ``pair_names``; pairs are
        numbered in the order they first appear, which is the order their forces are summed.
    pair_names : names of the pairs.
    """

    geometry: np.ndarray
    friction: np.ndarray
    pair: np.ndarray
    pair_names: tuple[str, ...]

    @property
    def n_planes(self) -> int:
        """Number of planes."""
        return self.geometry.shape[0]

    @property
    def n_pairs(self) -> int:
        """Number of surface pairs."""
        return len(self.pair_names)


def pack_plane_set(
    planes: Sequence[RigidPlane], dim: int, default_friction: FrictionLaw | None = None
) -> PackedPlanes:
    """Pack ``planes`` (dim-D RigidPlanes); a plane without a friction law takes
    ``default_friction`` (None: Frictionless). ContactParameterError if two planes of one
    pair differ in friction."""
    planes = list(planes)
    if default_friction is None:
        default_friction = Frictionless()
    geometry = pack_planes(planes, dim)
    friction = np.zeros((len(planes), 3))
    names: list[str] = []
    laws: list[np.ndarray] = []
    pair = np.zeros(len(planes), dtype=np.int64)
    for i, plane in enumerate(planes):
        law = (plane.friction if plane.friction is not None else default_friction).pack()
        if plane.pair not in names:
            names.append(plane.pair)
            laws.append(law)
        index = names.index(plane.pair)
        if not np.array_equal(laws[index], law):
            raise ContactParameterError(
                f"plane {plane.name!r} has another friction law than the other planes of "
                f"pair {plane.pair!r}: one pair, one law"
            )
        pair[i] = index
        friction[i] = law
    return PackedPlanes(geometry, friction, pair, tuple(names))
