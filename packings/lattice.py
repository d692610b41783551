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

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cached_property, partial

import numpy as np

from packings.model import Die, Packing

SQRT3 = float(np.sqrt(3.0))
DEFAULT_MATERIAL = "powder"
# Peak memory of `mpfem pack tetragonal` per disc (measured: 10^6 discs, 1.39 GB: arrays,
# neighbour search, the JSON text), used to name what a refused size would need.
LATTICE_BYTES_PER_DISC = 1400
# The largest lattice built: a compaction run meshes each disc with 10^2..10^3 elements, so 10^7
# discs are far beyond any run (the 10^6-particle run took 17.7 GB in 60 s) and would
# take about 10 GB and minutes to generate.
MAX_LATTICE_DISCS = 10_000_000


@dataclass(frozen=True)
class _Candidate:
    """An arrangement: its centres (in diameters, lowest/leftmost surfaces at 1/2), or its disc
    count and extent with a function that builds the centres when it is chosen."""

    rows: int
    columns: int
    variant: str
    built: np.ndarray | None
    count: int | None = None
    known_extent: np.ndarray | None = None
    build: Callable[[], np.ndarray] | None = None

    @cached_property
    def centres(self) -> np.ndarray:
        return self.built if self.built is not None else self.build()

    @property
    def n_discs(self) -> int:
        return len(self.built) if self.built is not None else int(self.count)

    @cached_property
    def extent(self) -> np.ndarray:
        if self.known_extent is not None:
            return self.known_extent
        return self.centres.max(axis=0) + 0.5

    @property
    def density(self) -> float:
        return self.n_discs * np.pi / 4.0 / float(np.prod(self.extent))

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
    d) = 0.8731, near the 0.876 cu-packings-2d reports for its 20-disc HCP packing (the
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
    best = _best(candidates(n) if n is not None else candidates(None, rows, columns), n)
    if best is None:
        raise ValueError(f"no {kind} arrangement has exactly {n} discs")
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


def _best(candidates: Iterator[_Candidate], n: int | None) -> _Candidate | None:
    """The densest die-like candidate of ``n`` discs (any number when None), ties to the most
    square and then to the first; the densest of all when none is die-like (module docstring).

    Streams the candidates, keeping two: the first of equal keys wins, as with ``max``.
    """
    best_die_like, best_any = None, None
    for candidate in candidates:
        if n is not None and candidate.n_discs != n:
            continue
        key = (round(candidate.density, 12), -candidate.squareness)
        if best_any is None or key > best_any[0]:
            best_any = (key, candidate)
        die_like = n is None or candidate.squareness <= np.log(2.0) + 1e-12
        if die_like and (best_die_like is None or key > best_die_like[0]):
            best_die_like = (key, candidate)
    chosen = best_die_like or best_any
    return None if chosen is None else chosen[1]


def _check_arguments(n, diameter, rows, columns, material) -> None:
    if (n is None) == (rows is None or columns is None):
        raise ValueError("give either n or both rows and columns")
    for name, value in (("n", n), ("rows", rows), ("columns", columns)):
        if value is not None and (
            isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1
        ):
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
    if isinstance(diameter, bool) or not isinstance(diameter, (int, float, np.number)):
        raise ValueError(f"diameter must be a positive length in mm, got {diameter!r}")
    if not np.isfinite(diameter) or diameter <= 0.0:
        raise ValueError(f"diameter must be a positive length in mm, got {diameter!r}")
    if not isinstance(material, str) or not material:
        raise ValueError("material must be a non-empty label")
    size = int(n) if n is not None else int(rows) * int(columns)
    check_lattice_size(size)


def check_lattice_size(n_discs: int) -> None:
    """Refuse (ValueError) a lattice of more than :data:`MAX_LATTICE_DISCS` discs, naming the
    memory it would need (:data:`LATTICE_BYTES_PER_DISC` bytes per disc)."""
    if n_discs > MAX_LATTICE_DISCS:
        need = _bytes_text(n_discs * LATTICE_BYTES_PER_DISC)
        limit = _bytes_text(MAX_LATTICE_DISCS * LATTICE_BYTES_PER_DISC)
        raise ValueError(
            f"a lattice of {n_discs:.3g} discs would need about {need} of memory to build and "
            f"write (about {LATTICE_BYTES_PER_DISC} bytes per disc); the limit is "
            f"{MAX_LATTICE_DISCS:.0e} discs ({limit}), far more than any compaction run can "
            "mesh: give fewer discs"
        )


def _bytes_text(n_bytes: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n_bytes >= size:
            return f"{n_bytes / size:.3g} {unit}"
    return f"{n_bytes / 1e3:.3g} kB"


def _shapes(n, rows, columns, sites_per_disc) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) to try, as two int arrays in the order tried: the given one, or all that
    can hold about ``n`` discs (r = 1..n, c within 2 of n sites_per_disc / r, c >= 1)."""
    if n is None:
        return np.array([rows]), np.array([columns])
    r = np.arange(1, n + 1)
    estimate = np.floor(n * sites_per_disc / r).astype(np.int64)
    c = estimate[:, None] + np.arange(-2, 3)[None, :]
    r = np.broadcast_to(r[:, None], c.shape)
    keep = c >= 1
    return r[keep], c[keep]


def _matching(n, counts: np.ndarray) -> np.ndarray:
    """Indices of the shapes worth building: all (rows/columns given) or those of ``n`` discs."""
    return np.arange(counts.size) if n is None else np.flatnonzero(counts == n)


def _tetragonal_candidates(n, rows=None, columns=None) -> Iterator[_Candidate]:
    shape_rows, shape_columns = _shapes(n, rows, columns, 1.0)
    for k in _matching(n, shape_rows * shape_columns):
        r, c = int(shape_rows[k]), int(shape_columns[k])
        i, j = np.meshgrid(np.arange(c), np.arange(r))
        yield _Candidate(r, c, "square", np.column_stack([i.ravel() + 0.5, j.ravel() + 0.5]))


def _hcp_candidates(n, rows=None, columns=None) -> Iterator[_Candidate]:
    shape_rows, shape_columns = _shapes(n, rows, columns, 1.0)
    equal = shape_rows * shape_columns
    alternating = np.where(
        (shape_columns < 2) | (shape_rows < 2), 0, equal - shape_rows // 2
    )  # 0: not built (no alternation in one row or of one-disc rows)
    wanted = np.union1d(_matching(n, equal), _matching(n, alternating))
    for k in wanted:
        r, c = int(shape_rows[k]), int(shape_columns[k])
        for variant, count in (("equal rows", equal[k]), ("alternating rows", alternating[k])):
            if variant == "alternating rows" and (c < 2 or r < 2):
                continue
            if n is not None and count != n:
                continue
            j = np.repeat(np.arange(r), c)
            i = np.tile(np.arange(c), r)
            if variant == "alternating rows":
                keep = ~((j % 2 == 1) & (i == c - 1))
                i, j = i[keep], j[keep]
            x = i + 0.5 + 0.5 * (j % 2)
            yield _Candidate(r, c, variant, np.column_stack([x, 0.5 + j * SQRT3 / 2]))


def _honeycomb_candidates(n, rows=None, columns=None) -> Iterator[_Candidate]:
    shape_rows, shape_columns = _shapes(n, rows, columns, 1.5)
    counts = {
        (parity, phase): _honeycomb_counts(shape_rows, shape_columns, parity, phase)
        for parity in (0, 1)
        for phase in range(3)
    }
    wanted = np.unique(np.concatenate([_matching(n, k) for k in counts.values()]))
    for k in wanted:
        r, c = int(shape_rows[k]), int(shape_columns[k])
        j, i = np.divmod(np.arange(r * c), c)
        for parity in (0, 1):
            x = i + 0.5 * ((j + parity) % 2)
            # Integer coordinates on the triangular lattice basis (1, 0), (1/2, sqrt3/2).
            a = np.rint(x - 0.5 * j).astype(int)
            for phase in range(3):
                if n is not None and counts[parity, phase][k] != n:
                    continue
                keep = (a - j - phase) % 3 != 0
                count = int(np.count_nonzero(keep))
                if not count:
                    continue
                # The extent of a built candidate, max(p) + 1/2 with p = pts - min(pts) + 1/2,
                # is ((max - min) + 1/2) + 1/2 to the last bit (rounding is monotonic).
                xs, js = x[keep], j[keep]
                span_x = (xs.max() - xs.min() + 0.5) + 0.5
                span_y = (js.max() * SQRT3 / 2 - js.min() * SQRT3 / 2 + 0.5) + 0.5
                for variant, extent in (
                    ("horizontal rows", np.array([span_x, span_y])),
                    ("vertical rows", np.array([span_y, span_x])),
                ):
                    yield _Candidate(
                        r,
                        c,
                        f"{variant}, empty-site phase {phase}",
                        None,
                        count=count,
                        known_extent=extent,
                        build=partial(_honeycomb_centres, xs, js, variant == "vertical rows"),
                    )


def _honeycomb_centres(xs: np.ndarray, js: np.ndarray, vertical: bool) -> np.ndarray:
    """Centres of the kept sites (x, row index), shifted to touch the walls at 1/2."""
    pts = np.column_stack([xs, js * SQRT3 / 2])
    if vertical:
        pts = pts[:, ::-1]
    return pts - pts.min(axis=0) + 0.5


# The kept sites of a honeycomb row repeat every 6 sites along the row and every 12 rows: the
# site pattern, computed once with the candidates' own expressions, gives the disc counts of all
# shapes at once without building them (tests/test_lattice.py checks it against built ones).
_PERIOD_SITES, _PERIOD_ROWS = 6, 12


def _honeycomb_row_pattern(parity: int, phase: int) -> np.ndarray:
    """Kept (1) or empty (0) sites i = 0..5 of rows j = 0..11, shape (12, 6)."""
    j, i = np.divmod(np.arange(_PERIOD_ROWS * _PERIOD_SITES), _PERIOD_SITES)
    x = i + 0.5 * ((j + parity) % 2)
    a = np.rint(x - 0.5 * j).astype(int)
    return ((a - j - phase) % 3 != 0).astype(np.int64).reshape(_PERIOD_ROWS, _PERIOD_SITES)


def _honeycomb_counts(rows: np.ndarray, columns: np.ndarray, parity: int, phase: int) -> np.ndarray:
    """Discs of the honeycomb candidates of these shapes (int arrays), for one parity and phase."""
    pattern = _honeycomb_row_pattern(parity, phase)
    prefix = np.concatenate([np.zeros((_PERIOD_ROWS, 1), np.int64), pattern.cumsum(axis=1)], 1)
    total = np.zeros(rows.shape, dtype=np.int64)
    for q in range(_PERIOD_ROWS):
        rows_of_class = (rows - q + _PERIOD_ROWS - 1) // _PERIOD_ROWS
        per_row = (columns // _PERIOD_SITES) * prefix[q, -1] + prefix[q, columns % _PERIOD_SITES]
        total += rows_of_class * per_row
    return total
