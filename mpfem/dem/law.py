"""Elastic-perfectly-plastic normal contact of rigid discs (2D, forces per unit thickness).

The law (Johnson, *Contact Mechanics*, Cambridge University Press 1985, ch. 6; Tabor, *The
Hardness of Metals*, Oxford 1951): once a contact is fully plastic its mean contact pressure is
the indentation hardness ``H ~ 3 sigma_y``, so the normal force per unit thickness is the
hardness times the contact width, ``F = H w``. Rigid discs do not deform, so the width is taken
from the geometry of their overlap: the flattened contact is the chord the two overlapping
circles (or the circle and the wall line) share,

    pair:  w = 2 sqrt(r1^2 - x^2),  x = (d^2 + r1^2 - r2^2) / (2 d),  d = |c1 - c2|
    wall:  w = 2 sqrt(r^2 - (r - delta)^2) = 2 sqrt(2 r delta - delta^2)

which for small overlaps delta is ``w ~ 2 sqrt(2 R* delta)`` (``R* = r1 r2 / (r1 + r2)``; for a
wall ``R* = r``). Before it yields the contact is a linear spring, ``F = k (delta - delta_p)``,
with the plane-strain line-contact stiffness ``k = (pi / 4) E*`` (Hertz line contact, Johnson
ch. 4: ``F = pi a^2 E* / (4 R*)`` for half-width ``a``, read with ``a^2 = R* delta``),
``1 / E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2`` (a rigid wall adds 0). The yield rule is the
usual elastic-perfectly-plastic one:

    trial  F_e = k (delta - delta_p)
    F_e <= H w(delta): elastic,  F = max(F_e, 0), delta_p unchanged
    F_e >  H w(delta): plastic,  F = H w(delta), delta_p = delta - F / k

so unloading is elastic with stiffness ``k`` from the plastic overlap ``delta_p`` on. With Cu
numbers (k ~ 52 GPa, H ~ 1 GPa) the elastic branch ends at delta ~ 1e-3 mm: the law is plastic
almost from the first touch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


class DemParameterError(ValueError):
    """A DEM input that is not physically valid (non-positive modulus, hardness, increment...)."""


@dataclass(frozen=True)
class PlasticDiscContact:
    """Elastic-perfectly-plastic disc contact (all discs of one material, rigid die walls).

    Parameters
    ----------
    youngs_modulus : float
        E of the discs, MPa.
    poisson_ratio : float
        nu of the discs, in (-1, 0.5).
    hardness : float
        Mean contact pressure of a fully plastic contact, MPa (``3 sigma_y``).
    """

    youngs_modulus: float
    poisson_ratio: float
    hardness: float

    def __post_init__(self) -> None:
        if not self.youngs_modulus > 0.0:
            raise DemParameterError(f"Young's modulus must be > 0 MPa, got {self.youngs_modulus}")
        if not -1.0 < self.poisson_ratio < 0.5:
            raise DemParameterError(f"Poisson ratio must be in (-1, 0.5), got {self.poisson_ratio}")
        if not self.hardness > 0.0:
            raise DemParameterError(f"hardness must be > 0 MPa, got {self.hardness}")

    @classmethod
    def from_flow_stress(
        cls, youngs_modulus: float, poisson_ratio: float, flow_stress: float
    ) -> PlasticDiscContact:
        """The law with hardness ``H = 3 sigma_y`` (flow stress ``sigma_y`` in MPa)."""
        return cls(youngs_modulus, poisson_ratio, 3.0 * flow_stress)

    @property
    def pair_stiffness(self) -> float:
        """Elastic stiffness of a disc-disc contact per unit thickness, MPa (N/mm per mm)."""
        return 0.25 * math.pi * self.youngs_modulus / (2.0 * (1.0 - self.poisson_ratio**2))

    @property
    def wall_stiffness(self) -> float:
        """Elastic stiffness of a disc-rigid-wall contact per unit thickness, MPa."""
        return 0.25 * math.pi * self.youngs_modulus / (1.0 - self.poisson_ratio**2)

    def pack(self) -> np.ndarray:
        """Kernel parameters ``[k_pair, k_wall, H]`` (MPa), shape (3,)."""
        return np.array([self.pair_stiffness, self.wall_stiffness, self.hardness])


@njit(cache=True)
def pair_chord(distance, radius_1, radius_2):
    """Length of the chord two overlapping circles share, mm (0 if they do not overlap)."""
    if distance >= radius_1 + radius_2 or distance <= abs(radius_1 - radius_2):
        return 0.0
    x = (distance * distance + radius_1 * radius_1 - radius_2 * radius_2) / (2.0 * distance)
    return 2.0 * math.sqrt(max(radius_1 * radius_1 - x * x, 0.0))


@njit(cache=True)
def wall_chord(overlap, radius):
    """Length of the chord a wall line cuts from a circle it overlaps by ``overlap``, mm."""
    if overlap <= 0.0:
        return 0.0
    depth = min(overlap, radius)
    return 2.0 * math.sqrt(2.0 * radius * depth - depth * depth)


@njit(cache=True)
def normal_force(overlap, plastic_overlap, stiffness, hardness, chord):
    """Elastic-perfectly-plastic normal force per unit thickness (N/mm), new plastic overlap (mm).

    ``overlap`` delta and ``plastic_overlap`` delta_p in mm, ``stiffness`` k and ``hardness`` H
    in MPa, ``chord`` the contact width w(delta) in mm (see the module docstring).
    """
    trial = stiffness * (overlap - plastic_overlap)
    limit = hardness * chord
    if trial > limit:
        return limit, overlap - limit / stiffness
    return max(trial, 0.0), plastic_overlap
