"""Ordered packings: recognise the lattice, and reduce it to its unit cell or column cell.

Units: mm. :func:`detect_lattice` recognises the two box-fitted lattices of
:mod:`packings.lattice` that a unit cell could stand for: the tetragonal (square) lattice and
HCP (staggered rows), and the mirror-walled HCP of :func:`packings.lattice.hcp_mirror`.
:func:`unit_cell` returns the one-disc cell of a square lattice, :func:`column_cell` the
one-column cell of a square lattice or a mirror-walled HCP.

Why one disc in a d x d die is the square lattice's unit cell
-------------------------------------------------------------
A rigid frictionless plane is a mirror plane: it takes no shear traction and holds the normal
displacement at its position, exactly what mirror symmetry imposes. The mirror planes of the
square lattice (spacing d = the diameter) run through the disc centres and midway between
discs, and in a box-fitted square lattice the die walls and punches lie on such planes (each
midway between a disc and its image). Pressed between smooth walls and frictionless punches, the
N x N compact is then a mirror-repeated copy of one disc in a d x d cavity with frictionless walls
and punches: every disc deforms identically, so the cell has the compact's relative density and
punch pressure at every punch travel, as long as the deformation stays symmetric (no buckling or
disc slipping out of the column). The unit cell gets friction 0 at its walls and at its punches:
its sides and ends stand for mirror planes, which carry no shear. It has no particle-particle
contact, so the particle-particle coefficient does not enter. The equivalence needs meshes with
the lattice's mirror symmetry: mesh both with ``[mesh] rotation = 0`` (a turned disc mesh is
not mirror-symmetric).

The difference to a real compact is the friction of the real punches: with particle-punch
friction (mu = 0.2 in cu-packings-2d) the top and bottom rows are held back where they touch the
punches, and the compact is no longer a mirror repetition of one cell.
``benchmarks/bench_unit_cell.py`` measures both differences.

HCP: the column cell of a mirror-walled compact
------------------------------------------------
A rectangular cell of the triangular lattice bounded by mirror planes cuts discs: its vertical
sides run through the disc centres of every other row, its horizontal sides through the centres
of a row. Between real punches (which touch the end rows, not cut them) only the vertical mirror
planes remain, and the smallest cell is one column d/2 wide, from punch to punch, holding one
half disc per row: the half of an even row's disc left of its centre (cut face on the cell's
right side) and the half of an odd row's disc right of its centre (cut face on the left side).
The cut faces carry the symmetry condition (no normal displacement, no shear), the round sides
touch the cell walls where the discs touch their mirror images. :func:`column_cell` builds it;
the half discs are meshed as the halves of the whole-disc O-grid (:func:`mpfem.mesh.disc.
half_unit_disc`). It stands for :func:`packings.lattice.hcp_mirror`, the HCP whose side walls are
mirror planes (odd rows end in half discs on the walls). The box-fitted :func:`packings.lattice.
hcp` has none: it leaves half-disc gaps at the side walls of the offset rows, so its compact is
not a mirror repetition of any cell.

Since the column keeps the punches, it keeps their friction and the particle friction as well
(the vertical mirror planes are mirror planes of the frictional problem too): only the die walls
must be frictionless. The same column reduces the square lattice: one column of whole discs,
d wide, for a compact with punch friction, where the one-disc cell needs frictionless punches.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from packings.lattice import SQRT3, hcp_mirror, tetragonal
from packings.model import Die, Packing

# Largest deviation of a centre, the radii or the die size from the ideal lattice, as a fraction
# of the diameter: far above the round-off of a generated or saved lattice (1e-15), far below any
# deliberate displacement (the touching tolerance of packings.model is 2.5e-3 of the diameter).
DEFAULT_TOLERANCE = 1e-4


class SymmetryError(ValueError):
    """A packing that has no unit cell this code can build (not a lattice, or HCP)."""


@dataclass(frozen=True)
class LatticeInfo:
    """A recognised ordered packing of equal discs.

    Parameters
    ----------
    kind : str
        ``"tetragonal"`` (square lattice) or ``"hcp"`` (rows offset by half a diameter).
    rows : int
        Number of horizontal rows.
    columns : int
        Discs in the longest row.
    spacing : float
        Centre distance of neighbours in a row (= the diameter), mm.
    row_spacing : float
        Vertical distance between rows, mm: d (tetragonal) or sqrt(3)/2 d (HCP).
    diameter : float
        Disc diameter, mm.
    variant : str
        ``"square"``, or for HCP ``"equal rows"`` (every row has ``columns`` discs),
        ``"alternating rows"`` (offset rows have one disc fewer), as :func:`packings.lattice.hcp`,
        or ``"mirror walls"`` (offset rows end in half discs on mirror walls), as
        :func:`packings.lattice.hcp_mirror`.
    material : str
        The material label of every disc.
    """

    kind: str
    rows: int
    columns: int
    spacing: float
    row_spacing: float
    diameter: float
    variant: str
    material: str

    def to_meta(self) -> dict[str, object]:
        """The fields as a JSON-serialisable dict (lengths in mm)."""
        return {
            "kind": self.kind,
            "rows": self.rows,
            "columns": self.columns,
            "spacing_mm": self.spacing,
            "row_spacing_mm": self.row_spacing,
            "diameter_mm": self.diameter,
            "variant": self.variant,
            "material": self.material,
        }


def detect_lattice(packing: Packing, tolerance: float = DEFAULT_TOLERANCE) -> LatticeInfo | None:
    """Recognise a box-fitted square lattice or HCP of equal discs of one material.

    The arrangement must be the one :mod:`packings.lattice` builds: rows ``d`` (square) or
    ``sqrt(3)/2 d`` (HCP) apart, the bottom row on the bottom punch, neighbours in a row touching,
    the first disc of an unshifted row on the left wall, HCP rows shifted by d/2 in turn, and the
    die the bounding box of the discs. A single row is reported as tetragonal.

    Parameters
    ----------
    packing : Packing
        A 2D packing (a 3D one gives None).
    tolerance : float
        Largest deviation of any centre, radius or die size from the ideal lattice, as a fraction
        of the mean diameter.

    Returns
    -------
    LatticeInfo or None
        None for anything else: random or perturbed packings, mixed sizes or materials, a die
        larger than the lattice.
    """
    if not np.isfinite(tolerance) or tolerance <= 0.0:
        raise ValueError(f"tolerance must be a positive fraction of the diameter, got {tolerance}")
    if packing.dim != 2 or packing.n_particles == 0 or len(set(packing.material.tolist())) != 1:
        return None
    diameter = float(packing.diameters.mean())
    slack = tolerance * diameter
    if np.ptp(packing.diameters) > slack:
        return None
    if packing.die.mirror_walls and packing.cut_sides().any():
        return _detect_mirror_hcp(packing, diameter, slack)
    rows = _rows(packing.centres, slack)
    counts = [len(row) for row in rows]
    for kind, row_spacing, variant, shifts in _arrangements(counts):
        sites = [
            np.column_stack(
                [
                    (np.arange(count) + 0.5 + shift) * diameter,
                    np.full(count, (0.5 + j * row_spacing) * diameter),
                ]
            )
            for j, (count, shift) in enumerate(zip(counts, shifts, strict=True))
        ]
        width = max((count + shift) * diameter for count, shift in zip(counts, shifts, strict=True))
        height = (1.0 + (len(counts) - 1) * row_spacing) * diameter
        misfit = max(float(np.abs(row - site).max()) for row, site in zip(rows, sites, strict=True))
        misfit = max(misfit, abs(packing.die.width - width), abs(packing.die.height - height))
        if misfit <= slack:
            return LatticeInfo(
                kind=kind,
                rows=len(counts),
                columns=max(counts),
                spacing=diameter,
                row_spacing=row_spacing * diameter,
                diameter=diameter,
                variant=variant,
                material=str(packing.material[0]),
            )
    return None


def _detect_mirror_hcp(packing: Packing, diameter: float, slack: float) -> LatticeInfo | None:
    """The mirror-walled HCP of :func:`packings.lattice.hcp_mirror`, or None."""
    rows = _rows(packing.centres, slack)
    columns = len(rows[0])
    ideal = hcp_mirror(len(rows), columns, diameter, str(packing.material[0]))
    if ideal.n_particles != packing.n_particles:
        return None
    expected = _rows(ideal.centres, slack)
    if [len(row) for row in rows] != [len(row) for row in expected]:
        return None
    misfit = max(float(np.abs(a - b).max()) for a, b in zip(rows, expected, strict=True))
    misfit = max(
        misfit,
        abs(packing.die.width - ideal.die.width),
        abs(packing.die.height - ideal.die.height),
    )
    if misfit > slack:
        return None
    return LatticeInfo(
        kind="hcp",
        rows=len(rows),
        columns=columns,
        spacing=diameter,
        row_spacing=SQRT3 / 2.0 * diameter,
        diameter=diameter,
        variant="mirror walls",
        material=str(packing.material[0]),
    )


def _rows(centres: np.ndarray, slack: float) -> list[np.ndarray]:
    """Centres grouped into horizontal rows (bottom to top), each sorted by x, mm."""
    order = np.argsort(centres[:, 1], kind="stable")
    y = centres[order, 1]
    breaks = np.flatnonzero(np.diff(y) > slack) + 1
    rows = []
    for members in np.split(order, breaks):
        row = centres[members]
        rows.append(row[np.argsort(row[:, 0], kind="stable")])
    return rows


def _arrangements(counts: list[int]):
    """(kind, row spacing / d, variant, shift of each row / d) that could give these row counts."""
    n_rows = len(counts)
    if len(set(counts)) == 1:
        yield "tetragonal", 1.0, "square", [0.0] * n_rows
    if n_rows < 2:
        return
    for first in (0, 1):
        shifts = [0.5 * ((j + first) % 2) for j in range(n_rows)]
        long_rows = {count for count, shift in zip(counts, shifts, strict=True) if shift == 0.0}
        short_rows = {count for count, shift in zip(counts, shifts, strict=True) if shift > 0.0}
        if len(long_rows) != 1 or len(short_rows) != 1:
            continue
        (long,), (short,) = long_rows, short_rows
        if short == long:
            yield "hcp", SQRT3 / 2.0, "equal rows", shifts
        elif short == long - 1 and short >= 1:
            yield "hcp", SQRT3 / 2.0, "alternating rows", shifts


def unit_cell(packing: Packing, tolerance: float = DEFAULT_TOLERANCE) -> Packing:
    """The unit cell of a box-fitted square lattice: one disc in a d x d die.

    Run it with friction 0 at the die walls and punches (``[contact] friction = 0``,
    ``wall_friction = 0``): its walls and punches stand for the lattice's mirror planes. It then
    reproduces the relative density and punch pressure (MPa) of the whole compact pressed between
    smooth walls and frictionless punches; see the module docstring.

    Parameters
    ----------
    packing : Packing
        A square lattice as :func:`packings.lattice.tetragonal` builds it.
    tolerance : float
        As :func:`detect_lattice`.

    Returns
    -------
    Packing
        One disc of the lattice's diameter (mm) and material in a die of one diameter square;
        ``meta["unit_cell_of"]`` records the lattice it stands for.

    Raises
    ------
    SymmetryError
        For a packing that is not a recognised lattice, and for HCP (its mirror cell needs half
        and quarter discs, which per-disc meshes cannot make).
    """
    info = detect_lattice(packing, tolerance)
    if info is None:
        raise SymmetryError(
            "the packing is not a box-fitted square or HCP lattice of equal discs of one material "
            f"(within {tolerance:g} of the diameter): it has no unit cell"
        )
    if info.kind == "hcp":
        raise SymmetryError(
            f"HCP ({info.rows} rows, {info.variant}) has no one-disc unit cell: a mirror cell "
            "of staggered rows between frictionless punches cuts discs into quarters; "
            + (
                "use column_cell (one column of half discs, punch to punch)"
                if info.variant == "mirror walls"
                else "its box-fitted walls are no mirror planes either: build the compact with "
                "packings.lattice.hcp_mirror and use column_cell"
            )
        )
    cell = tetragonal(rows=1, columns=1, diameter=info.diameter, material=info.material)
    meta = dict(cell.meta) | {"unit_cell_of": info.to_meta() | {"n": packing.n_particles}}
    return dataclasses.replace(cell, meta=meta).validate()


def column_cell(packing: Packing, tolerance: float = DEFAULT_TOLERANCE) -> Packing:
    """The column cell of a square lattice or a mirror-walled HCP: one column, punch to punch.

    Run it with the compact's scene: the particle and punch friction stay (the cell keeps the
    punches and the particle contacts), the die walls must be frictionless (``wall_friction = 0``),
    and the meshes unturned (``[mesh] rotation = 0``); for HCP the fineness must give an even
    number of core divisions (half discs, see :func:`mpfem.mesh.disc.half_unit_disc`). It
    reproduces the compact's relative density and punch pressure (MPa) at every punch travel as
    long as the deformation keeps the mirror symmetry (see the module docstring).

    Parameters
    ----------
    packing : Packing
        A square lattice (:func:`packings.lattice.tetragonal`) or a mirror-walled HCP
        (:func:`packings.lattice.hcp_mirror`).
    tolerance : float
        As :func:`detect_lattice`.

    Returns
    -------
    Packing
        Square lattice: ``rows`` whole discs in a die one diameter wide. HCP: ``rows`` half
        discs in a mirror-walled die half a diameter wide, even rows cut by the right wall, odd
        rows by the left. ``meta["unit_cell_of"]`` records the lattice it stands for.

    Raises
    ------
    SymmetryError
        For a packing that is not a recognised lattice, and for the box-fitted HCP.
    """
    info = detect_lattice(packing, tolerance)
    if info is None or (info.kind == "hcp" and info.variant != "mirror walls"):
        raise SymmetryError(
            "the packing is not a square lattice or a mirror-walled HCP of equal discs of one "
            f"material (within {tolerance:g} of the diameter): it has no column cell"
            + (
                "; the box-fitted HCP leaves half-disc gaps at its walls, which are no mirror "
                "planes: build it with packings.lattice.hcp_mirror"
                if info is not None
                else ""
            )
        )
    meta = {"generator": "column_cell", "unit_cell_of": info.to_meta() | {"n": packing.n_particles}}
    if info.kind == "tetragonal":
        column = tetragonal(
            rows=info.rows, columns=1, diameter=info.diameter, material=info.material
        )
        return dataclasses.replace(column, meta=meta).validate()
    d = info.diameter
    rows = np.arange(info.rows)
    centres = np.column_stack([np.where(rows % 2 == 0, 0.5 * d, 0.0), (0.5 + rows * SQRT3 / 2) * d])
    return Packing(
        die=Die(width=0.5 * d, height=packing.die.height, mirror_walls=True),
        centres=centres,
        radii=np.full(info.rows, 0.5 * d),
        material=np.full(info.rows, info.material),
        meta=meta,
    ).validate()
