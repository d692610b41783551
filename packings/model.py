"""The packing: particles (discs or spheres) in a rectangular die cavity.

Coordinates are in mm. The die cavity spans ``[0, width]`` along x, ``[0, depth]`` along y in 3D,
and ``[0, height]`` along the vertical axis, which is always the last coordinate (y in 2D, z in
3D). The bottom punch is the plane ``vertical = 0``, the top punch the plane ``vertical = height``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

# Overlaps (between particles, or with a wall) deeper than this fraction of the smaller radius
# are refused: settled DEM packings carry tiny overlaps, anything larger is a broken input.
OVERLAP_TOLERANCE = 0.01
# Two surfaces closer than this fraction of the smaller radius count as touching.
CONTACT_TOLERANCE = 0.005
# A disc whose centre lies within this fraction of its radius of a mirror wall is cut by it.
MIRROR_CENTRE_TOLERANCE = 1e-9


class PackingError(ValueError):
    """A packing that is not physically valid (overlap, outside the die, bad numbers)."""


@dataclass(frozen=True)
class Die:
    """Rigid die cavity.

    Parameters
    ----------
    width : float
        Cavity extent along x, mm.
    height : float
        Cavity height (bottom punch to top punch), mm.
    depth : float or None
        Cavity extent along y in 3D, mm; None in 2D.
    mirror_walls : bool
        2D only: the side walls x = 0 and x = width are mirror planes of a larger compact. A disc
        centred on such a wall is then half a disc, cut by the wall (the half inside the die),
        its cut face held on the wall by a symmetry condition (no normal displacement, no shear);
        see :meth:`Packing.cut_sides`. The walls must then be frictionless.
    """

    width: float
    height: float
    depth: float | None = None
    mirror_walls: bool = False

    @property
    def dim(self) -> int:
        """Spatial dimension of the die (2 or 3)."""
        return 2 if self.depth is None else 3

    @property
    def extent(self) -> np.ndarray:
        """Cavity size along each axis, mm, shape (dim,)."""
        if self.depth is None:
            return np.array([self.width, self.height])
        return np.array([self.width, self.depth, self.height])

    @property
    def measure(self) -> float:
        """Cavity area (2D, mm^2) or volume (3D, mm^3)."""
        return float(np.prod(self.extent))


@dataclass(frozen=True)
class Packing:
    """Particles in a die.

    Parameters
    ----------
    die : Die
        The rigid cavity.
    centres : ndarray, shape (N, dim)
        Particle centres, mm.
    radii : ndarray, shape (N,)
        Particle radii, mm.
    material : ndarray of str, shape (N,)
        Material label of each particle (matched to a scene's materials).
    meta : dict
        Provenance: generator name, its settings, seed (JSON-serialisable).

    Construction does not validate; call :meth:`validate` (``packings.io.load`` always does).
    """

    die: Die
    centres: np.ndarray
    radii: np.ndarray
    material: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "centres", np.asarray(self.centres, dtype=float))
        object.__setattr__(self, "radii", np.asarray(self.radii, dtype=float))
        object.__setattr__(self, "material", np.asarray(self.material, dtype=str))

    # ---- basic sizes -------------------------------------------------------------------------
    @property
    def dim(self) -> int:
        """Spatial dimension (2: discs, 3: spheres)."""
        return self.die.dim

    @property
    def n_particles(self) -> int:
        """Number of particles."""
        return len(self.radii)

    @property
    def diameters(self) -> np.ndarray:
        """Particle diameters, mm, shape (N,)."""
        return 2.0 * self.radii

    def cut_sides(self) -> np.ndarray:
        """Which discs a mirror wall cuts, shape (N,) int: +1 centred on the left wall (the half
        x >= 0 is the particle), -1 centred on the right wall (the half x <= width), 0 whole.

        All zeros unless ``die.mirror_walls``.
        """
        sides = np.zeros(self.n_particles, dtype=np.int64)
        if not self.die.mirror_walls or self.dim != 2:
            return sides
        slack = MIRROR_CENTRE_TOLERANCE * self.radii
        sides[np.abs(self.centres[:, 0]) <= slack] = 1
        sides[np.abs(self.centres[:, 0] - self.die.width) <= slack] = -1
        return sides

    def particle_measures(self) -> np.ndarray:
        """Area (2D, mm^2) or volume (3D, mm^3) of each particle inside the die, shape (N,):
        half the disc for a disc cut by a mirror wall."""
        if self.dim == 2:
            return np.pi * self.radii**2 * np.where(self.cut_sides() != 0, 0.5, 1.0)
        return 4.0 / 3.0 * np.pi * self.radii**3

    def solid_measure(self) -> float:
        """Total solid area (2D, mm^2) or volume (3D, mm^3)."""
        return float(self.particle_measures().sum())

    def relative_density(self) -> float:
        """Solid area (volume) over die cavity area (volume), dimensionless."""
        return self.solid_measure() / self.die.measure

    def size_statistics(self) -> dict[str, float]:
        """Number-based diameter statistics, mm: mean, std, min, max, D10, D50, D90."""
        d = self.diameters
        d10, d50, d90 = np.percentile(d, [10.0, 50.0, 90.0])
        return {
            "mean": float(d.mean()),
            "std": float(d.std()),
            "min": float(d.min()),
            "max": float(d.max()),
            "D10": float(d10),
            "D50": float(d50),
            "D90": float(d90),
        }

    def mass_fractions(self, densities: dict[str, float]) -> dict[str, float]:
        """Mass fraction of each material given its density (g/cm^3)."""
        missing = sorted(set(self.material) - set(densities))
        if missing:
            raise PackingError(f"no density given for material(s) {', '.join(missing)}")
        rho = np.array([densities[m] for m in self.material])
        mass = rho * self.particle_measures()
        return {m: float(mass[self.material == m].sum() / mass.sum()) for m in sorted(densities)}

    # ---- contacts ----------------------------------------------------------------------------
    def pair_gaps(self) -> tuple[np.ndarray, np.ndarray]:
        """Neighbouring pairs and their surface gaps.

        Returns
        -------
        pairs : ndarray of int, shape (M, 2)
            Index pairs (i < j) whose surfaces are within the largest radius of each other.
        gaps : ndarray, shape (M,)
            Surface gap |x_i - x_j| - r_i - r_j, mm (negative: overlap).
        """
        if self.n_particles < 2:
            return np.zeros((0, 2), dtype=int), np.zeros(0)
        reach = 2.0 * self.radii.max() * (1.0 + CONTACT_TOLERANCE) + 1e-12
        pairs = cKDTree(self.centres).query_pairs(reach, output_type="ndarray")
        pairs = np.sort(pairs, axis=1)
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
        dist = np.linalg.norm(self.centres[pairs[:, 0]] - self.centres[pairs[:, 1]], axis=1)
        return pairs, dist - self.radii[pairs[:, 0]] - self.radii[pairs[:, 1]]

    def wall_gaps(self) -> np.ndarray:
        """Gap from each particle to each die wall, mm, shape (N, 2*dim).

        Column order: for each axis, the low wall then the high wall (2D: left, right, bottom
        punch, top punch). A disc cut by a mirror wall has gap 0 to it (its cut face lies on it).
        """
        lo = self.centres - self.radii[:, None]
        hi = self.die.extent[None, :] - self.centres - self.radii[:, None]
        sides = self.cut_sides()
        lo[sides == 1, 0] = 0.0
        hi[sides == -1, 0] = 0.0
        return np.stack([lo, hi], axis=2).reshape(self.n_particles, -1)

    def touching_pairs(self, tolerance: float = CONTACT_TOLERANCE) -> np.ndarray:
        """Pairs (i < j) whose gap is below ``tolerance`` x the smaller radius, shape (M, 2)."""
        pairs, gaps = self.pair_gaps()
        rmin = np.minimum(self.radii[pairs[:, 0]], self.radii[pairs[:, 1]])
        return pairs[gaps <= tolerance * rmin]

    def coordination_numbers(
        self, tolerance: float = CONTACT_TOLERANCE, walls: bool = True
    ) -> np.ndarray:
        """Contacts per particle, wall and punch contacts counted when ``walls``, shape (N,)."""
        cn = np.zeros(self.n_particles, dtype=int)
        pairs = self.touching_pairs(tolerance)
        np.add.at(cn, pairs.ravel(), 1)
        if walls:
            cn += (self.wall_gaps() <= tolerance * self.radii[:, None]).sum(axis=1)
        return cn

    # ---- validation --------------------------------------------------------------------------
    def validate(self) -> Packing:
        """Check the packing and return it; raise :class:`PackingError` naming the problem."""
        n, dim = self.n_particles, self.dim
        if self.centres.shape != (n, dim):
            raise PackingError(
                f"centres have shape {self.centres.shape}, expected ({n}, {dim}) for {n} "
                f"particles in {dim}D"
            )
        if self.material.shape != (n,):
            raise PackingError(f"{len(self.material)} material labels for {n} particles")
        if n == 0:
            raise PackingError("the packing has no particles")
        for name, value in (("width", self.die.width), ("height", self.die.height)) + (
            (("depth", self.die.depth),) if dim == 3 else ()
        ):
            if not np.isfinite(value) or value <= 0.0:
                raise PackingError(f"die {name} must be a positive finite length, got {value}")
        if self.die.mirror_walls and dim != 2:
            raise PackingError("mirror walls are implemented for 2D packings only")
        bad = np.flatnonzero(~np.isfinite(self.centres).all(axis=1) | ~np.isfinite(self.radii))
        if bad.size:
            raise PackingError(f"particle {bad[0]} has a non-finite centre or radius")
        bad = np.flatnonzero(self.radii <= 0.0)
        if bad.size:
            raise PackingError(f"particle {bad[0]} has non-positive radius {self.radii[bad[0]]}")
        self._check_containment()
        self._check_overlaps()
        return self

    def _check_containment(self) -> None:
        depth = -self.wall_gaps() / self.radii[:, None]
        worst = np.unravel_index(np.argmax(depth), depth.shape)
        if depth[worst] > OVERLAP_TOLERANCE:
            i, wall = int(worst[0]), _wall_name(int(worst[1]), self.dim)
            raise PackingError(
                f"particle {i} (centre {self.centres[i].round(6).tolist()} mm, radius "
                f"{self.radii[i]:.6g} mm) is outside the die: it crosses the {wall} by "
                f"{depth[worst] * self.radii[i]:.3g} mm"
                + (
                    " (a disc cut by a mirror wall must have its centre on the wall)"
                    if self.die.mirror_walls and worst[1] < 2
                    else ""
                )
            )

    def _check_overlaps(self) -> None:
        pairs, gaps = self.pair_gaps()
        if not len(pairs):
            return
        rmin = np.minimum(self.radii[pairs[:, 0]], self.radii[pairs[:, 1]])
        depth = -gaps / rmin
        k = int(np.argmax(depth))
        if depth[k] > OVERLAP_TOLERANCE:
            i, j = pairs[k]
            raise PackingError(
                f"particles {i} and {j} overlap by {-gaps[k]:.3g} mm "
                f"({100 * depth[k]:.2f}% of the smaller radius; at most "
                f"{100 * OVERLAP_TOLERANCE:g}% allowed)"
            )


def _wall_name(column: int, dim: int) -> str:
    names = {
        2: ["left wall", "right wall", "bottom punch", "top punch"],
        3: ["wall x=0", "wall x=width", "wall y=0", "wall y=depth", "bottom punch", "top punch"],
    }
    return names[dim][column]


def fit_die(centres: np.ndarray, radii: np.ndarray, width: float | None = None) -> Die:
    """The 2D die whose walls touch the outermost discs (or of given ``width``, mm).

    The cavity height is the top of the highest particle. Centres must already be shifted so the
    lowest and leftmost surfaces sit at 0.
    """
    top = float((centres[:, -1] + radii).max())
    if width is None:
        width = float((centres[:, 0] + radii).max())
    return Die(width=width, height=top)
