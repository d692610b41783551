"""Ordered 2D packings of equal discs, fitted to the die walls: tetragonal, HCP, honeycomb.

Each generator takes the number of discs ``n`` (the arrangement is then chosen as described
below) or explicit ``rows`` and ``columns``, and the disc diameter (mm). The die is the bounding
box of the discs: the outermost discs touch the side walls and the bottom punch, the cavity height
is the top of the highest disc.

Choosing the arrangement for a given ``n``: among all arrangements with exactly ``n`` discs, the
one with the highest relative density whose height/width ratio lies in [1/2, 2] (a die-like
shape); ties go to the shape nearest a square. Without such a candidate the densest one is taken.

Densities against the paper cu-packings-2d (box measure: solid area / die width x height):

- tetragonal, n=16: 4 x 4, rho = pi/4 = 0.7854 exactly. The paper reports 0.782 for its
  DEM-built 16-disc packing: 0.4% lower, as from a small clearance between its discs and walls.
- HCP, n=20: 4 rows of 5 (rows offset by d/2, die width 5.5 d), rho = 0.7937. The paper reports
  0.876, which no box-fitted arrangement of 20 equal discs in staggered rows reaches (the densest,
  2 rows of 10, gives 0.802). The half-disc gaps at the side walls of the offset rows cost 9%;
  without them (5 rows of 4 in a die exactly 4 d wide, as for periodic side boundaries) the box
  density is 0.880. The paper's figure is therefore not a box measure of a wall-fitted lattice.
- honeycomb, n=80: 16 rows of 7 triangular-lattice sites with every third site empty, rho =
  0.5988 (the infinite lattice: pi / (3 sqrt 3) = 0.6046; the paper, built by hand: 0.602).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from packings.model import Die, Packing

SQRT3 = float(np.sqrt(3.0))
DEFAULT_MATERIAL = "powder"


@dataclass(frozen=True)
class _Candidate:
    rows: int
    columns: int
    variant: str
    centres: np.ndarray  # in units of the diameter, lowest/leftmost surfaces at 0

    @property
    def extent(self) -> np.ndarray:
        return self.centres.max(axis=0) + 0.5

    @property
    def density(self) -> float:
        return len(self.centres) * np.pi / 4.0 / float(np.prod(self.extent))

    @property
    def squareness(self) -> float:
        w, h = self.extent
        return abs(np.log(h / w))


def tetragonal(
    n: int | None = None,
    diameter: float = 1.0,
    rows: int | None = None,
    columns: int | None = None,
    material: str = DEFAULT_MATERIAL,
) -> Packing:
    """Square lattice of equal discs, each touching its four neighbours (rho = pi/4).

    Parameters
    ----------
    n : int, optional
        Number of discs; the arrangement is chosen as in the module docstring.
    diameter : float
        Disc diameter, mm.
    rows, columns : int, optional
        Explicit lattice size, instead of ``n``.
    material : str
        Material label of every disc.
    """
    return _build("tetragonal", _tetragonal_candidates, n, diameter, rows, columns, material)


def hcp(
    n: int | None = None,
    diameter: float = 1.0,
    rows: int | None = None,
    columns: int | None = None,
    material: str = DEFAULT_MATERIAL,
) -> Packing:
    """Hexagonal close packing: horizontal rows, each offset by half a diameter from the last.

    Two row patterns are considered: ``columns`` discs in every row (die width
    (columns + 1/2) d), or rows alternating ``columns`` and ``columns - 1`` discs (width
    columns x d, both walls touched by every long row). Row spacing is sqrt(3)/2 d. Parameters as
    :func:`tetragonal`.
    """
    return _build("hcp", _hcp_candidates, n, diameter, rows, columns, material)


def hcp_mirror(
    rows: int,
    columns: int,
    diameter: float = 1.0,
    material: str = DEFAULT_MATERIAL,
) -> Packing:
    """HCP between mirror walls: a slice of the infinite triangular lattice, columns x d wide.

    Even rows (from the bottom, the first on the bottom punch) hold ``columns`` whole discs
    touching both walls; odd rows, offset by d/2, hold ``columns - 1`` whole discs and a half
    disc on each wall, cut by it (``Die.mirror_walls``). The side walls are then mirror planes
    of the lattice, so the compact is a slice of the infinite lattice, and
    :func:`packings.symmetry.column_cell` reduces it to one column of half discs d/2 wide. Every
    row holds ``columns`` disc areas: 4 rows of 5 give rho = 20 (pi/4) d^2 / (5 d (1 + 3 sqrt(3)/2)
    d) = 0.8729, near the 0.876 cu-packings-2d reports for its 20-disc HCP packing (the
    box-fitted :func:`hcp`: 0.7937).

    Parameters
    ----------
    rows : int
        Number of rows, >= 1.
    columns : int
        Whole discs of an even row, >= 1.
    diameter : float
        Disc diameter, mm.
    material : str
        Material label of every disc.
    """
    _check_arguments(None, diameter, rows, columns, material)
    centres = []
    for j in range(rows):
        x = np.arange(columns) + 0.5 if j % 2 == 0 else np.arange(columns + 1.0)
        centres.append(np.column_stack([x, np.full(len(x), 0.5 + j * SQRT3 / 2)]))
    centres = np.vstack(centres) * diameter
    height = (1.0 + (rows - 1) * SQRT3 / 2) * diameter
    settings = {"n": len(centres), "diameter_mm": diameter, "rows": rows, "columns": columns}
    settings |= {"variant": "mirror walls"}
    return Packing(
        die=Die(width=columns * diameter, height=height, mirror_walls=True),
        centres=centres,
        radii=np.full(len(centres), 0.5 * diameter),
        material=np.full(len(centres), material),
        meta={"generator": "hcp", "settings": settings},
    )


def honeycomb(
    n: int | None = None,
    diameter: float = 1.0,
    rows: int | None = None,
    columns: int | None = None,
    material: str = DEFAULT_MATERIAL,
) -> Packing:
    """Honeycomb: a triangular lattice (spacing d) with every third site empty; 3 neighbours each.

    ``rows`` and ``columns`` count the rows of the underlying triangular lattice and its sites
    per row (before a third are emptied); the lattice is tried with horizontal and with vertical
    rows, and with each placement of the empty sites. Parameters as :func:`tetragonal`.
    """
    return _build("honeycomb", _honeycomb_candidates, n, diameter, rows, columns, material)


def _build(kind, candidates, n, diameter, rows, columns, material) -> Packing:
    _check_arguments(n, diameter, rows, columns, material)
    if n is not None:
        found = [c for c in candidates(n) if len(c.centres) == n]
        if not found:
            raise ValueError(f"no {kind} arrangement has exactly {n} discs")
        die_like = [c for c in found if c.squareness <= np.log(2.0) + 1e-12] or found
    else:
        die_like = list(candidates(None, rows, columns))
    best = max(die_like, key=lambda c: (round(c.density, 12), -c.squareness))
    centres = best.centres * diameter
    width, height = (best.extent * diameter).tolist()
    settings = {"n": len(centres), "diameter_mm": diameter, "rows": best.rows}
    settings |= {"columns": best.columns, "variant": best.variant}
    return Packing(
        die=Die(width=width, height=height),
        centres=centres,
        radii=np.full(len(centres), 0.5 * diameter),
        material=np.full(len(centres), material),
        meta={"generator": kind, "settings": settings},
    )


def _check_arguments(n, diameter, rows, columns, material) -> None:
    if (n is None) == (rows is None or columns is None):
        raise ValueError("give either n or both rows and columns")
    for name, value in (("n", n), ("rows", rows), ("columns", columns)):
        if value is not None and (not isinstance(value, (int, np.integer)) or value < 1):
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
    if not np.isfinite(diameter) or diameter <= 0.0:
        raise ValueError(f"diameter must be a positive length in mm, got {diameter!r}")
    if not isinstance(material, str) or not material:
        raise ValueError("material must be a non-empty label")


def _shapes(n, rows, columns, sites_per_disc) -> Iterator[tuple[int, int]]:
    """(rows, columns) to try: the given one, or all that can hold about ``n`` discs."""
    if n is None:
        yield rows, columns
        return
    for r in range(1, n + 1):
        estimate = n * sites_per_disc / r
        for c in range(max(1, int(estimate) - 2), int(estimate) + 3):
            yield r, c


def _tetragonal_candidates(n, rows=None, columns=None) -> Iterator[_Candidate]:
    for r, c in _shapes(n, rows, columns, 1.0):
        i, j = np.meshgrid(np.arange(c), np.arange(r))
        yield _Candidate(r, c, "square", np.column_stack([i.ravel() + 0.5, j.ravel() + 0.5]))


def _hcp_candidates(n, rows=None, columns=None) -> Iterator[_Candidate]:
    for r, c in _shapes(n, rows, columns, 1.0):
        for variant in ("equal rows", "alternating rows"):
            if variant == "alternating rows" and (c < 2 or r < 2):
                continue
            centres = []
            for j in range(r):
                count = c - 1 if variant == "alternating rows" and j % 2 else c
                x = np.arange(count) + 0.5 + 0.5 * (j % 2)
                centres.append(np.column_stack([x, np.full(count, 0.5 + j * SQRT3 / 2)]))
            yield _Candidate(r, c, variant, np.vstack(centres))


def _honeycomb_candidates(n, rows=None, columns=None) -> Iterator[_Candidate]:
    for r, c in _shapes(n, rows, columns, 1.5):
        j, i = np.divmod(np.arange(r * c), c)
        for parity in (0, 1):
            x = i + 0.5 * ((j + parity) % 2)
            # Integer coordinates on the triangular lattice basis (1, 0), (1/2, sqrt3/2).
            a = np.rint(x - 0.5 * j).astype(int)
            for phase in range(3):
                keep = (a - j - phase) % 3 != 0
                if not keep.any():
                    continue
                pts = np.column_stack([x[keep], j[keep] * SQRT3 / 2])
                for variant, p in (("horizontal rows", pts), ("vertical rows", pts[:, ::-1])):
                    p = p - p.min(axis=0) + 0.5
                    yield _Candidate(r, c, f"{variant}, empty-site phase {phase}", p)
