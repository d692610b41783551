"""Lattice detection, the square lattice's unit cell, and the cell against a whole compact."""

import json
from dataclasses import replace

import numpy as np
import pytest
from cu_material import CU

import packings
from mpfem.compaction import run_compaction
from mpfem.results import MemoryRecorder
from mpfem.scene import build_scene
from packings import (
    LatticeInfo,
    SymmetryError,
    column_cell,
    detect_lattice,
    lattice,
    unit_cell,
)
from packings.deposit import deposit
from packings.io import dumps, from_dict
from packings.model import Die, Packing
from packings.sizes import monodisperse
from packings.symmetry import DEFAULT_TOLERANCE

DIAMETER = 2.0


def _shifted(packing: Packing, index: int, shift: float) -> Packing:
    """``packing`` with particle ``index`` moved by ``shift`` mm along x."""
    centres = packing.centres.copy()
    centres[index, 0] += shift
    return Packing(packing.die, centres, packing.radii, packing.material, packing.meta)


@pytest.mark.parametrize("n", [1, 4, 16, 25])
def test_detects_tetragonal(n):
    """Generated square lattices of 1, 4, 16, 25 discs are recognised with the generator's rows
    and columns and spacing = d (the ideal sites are recomputed: round-off 1e-14 of d)."""
    p = lattice.tetragonal(n, DIAMETER, material="Cu")
    info = detect_lattice(p)
    settings = p.meta["settings"]
    assert info is not None and info.kind == "tetragonal" and info.variant == "square"
    assert (info.rows, info.columns) == (settings["rows"], settings["columns"])
    assert info.rows * info.columns == n
    assert (info.spacing, info.row_spacing, info.diameter) == pytest.approx((DIAMETER,) * 3, 1e-14)
    assert info.material == "Cu"


def test_detects_hcp_20_and_alternating_rows():
    """HCP of 20 discs (4 rows of 5) and an alternating-rows HCP (3 rows of 5, 4, 5) are
    recognised as HCP with row spacing sqrt(3)/2 d (round-off 1e-14 of d), not as square."""
    info = detect_lattice(lattice.hcp(20, DIAMETER))
    assert info is not None and info.kind == "hcp" and info.variant == "equal rows"
    assert (info.rows, info.columns) == (4, 5)
    assert info.row_spacing == pytest.approx(np.sqrt(3.0) / 2.0 * DIAMETER, rel=1e-14)
    alternating = lattice.hcp(rows=3, columns=5, diameter=DIAMETER)
    assert alternating.meta["settings"]["variant"] == "alternating rows"
    info = detect_lattice(alternating)
    assert info is not None and (info.kind, info.variant) == ("hcp", "alternating rows")
    assert (info.rows, info.columns) == (3, 5) and alternating.n_particles == 14


def test_detection_survives_the_packing_file():
    """A lattice written to and read back from its JSON text is still recognised: the file keeps
    every digit the tolerance (1e-4 of d) needs."""
    p = from_dict(json.loads(dumps(lattice.hcp(20, DIAMETER))))
    assert detect_lattice(p) == detect_lattice(lattice.hcp(20, DIAMETER))


def test_random_deposit_is_not_a_lattice():
    """16 equal discs deposited by gravity in a die exactly 4 d wide (room for a 4 x 4 square
    lattice) do not form one: no lattice is detected."""
    p = deposit(monodisperse(16, DIAMETER), width=4 * DIAMETER, seed=1)
    assert detect_lattice(p) is None


def test_perturbed_lattices_are_rejected_within_tolerance():
    """One disc of a 4 x 4 lattice moved by 10 x the tolerance is not a lattice; moved by a tenth
    of it, it still is: the tolerance (a fraction of d) decides, in both directions."""
    p = lattice.tetragonal(16, DIAMETER)
    assert detect_lattice(_shifted(p, 5, 10 * DEFAULT_TOLERANCE * DIAMETER)) is None
    assert detect_lattice(_shifted(p, 5, 0.1 * DEFAULT_TOLERANCE * DIAMETER)) is not None
    rng = np.random.default_rng(3)
    jitter = rng.uniform(-0.01, 0.01, p.centres.shape) * DIAMETER
    jittered = Packing(p.die, p.centres + jitter, p.radii, p.material)
    assert detect_lattice(jittered) is None


def test_mixed_sizes_materials_and_other_packings_are_rejected():
    """A square lattice with one disc 1% smaller, one with two materials, one in a die taller
    than the lattice, a honeycomb and a 3D packing: none is a recognised lattice."""
    p = lattice.tetragonal(16, DIAMETER)
    radii = p.radii.copy()
    radii[0] *= 0.99
    assert detect_lattice(Packing(p.die, p.centres, radii, p.material)) is None
    material = p.material.copy()
    material[0] = "Fe"
    assert detect_lattice(Packing(p.die, p.centres, p.radii, material)) is None
    taller = Die(width=p.die.width, height=p.die.height + 0.1 * DIAMETER)
    assert detect_lattice(Packing(taller, p.centres, p.radii, p.material)) is None
    assert detect_lattice(lattice.honeycomb(80, DIAMETER)) is None
    sphere = Packing(Die(2.0, 2.0, 2.0), [[1.0, 1.0, 1.0]], [1.0], ["powder"])
    assert detect_lattice(sphere) is None
    with pytest.raises(ValueError, match="tolerance"):
        detect_lattice(p, tolerance=0.0)


def test_unit_cell_geometry():
    """The cell of a 4 x 4 Cu lattice is one Cu disc of the same diameter centred in a d x d die:
    its box density equals the compact's, pi/4 (round-off 1e-14); meta names the lattice."""
    compact = lattice.tetragonal(16, DIAMETER, material="Cu")
    cell = unit_cell(compact)
    assert cell.n_particles == 1 and cell.material.tolist() == ["Cu"]
    assert (cell.die.width, cell.die.height) == pytest.approx((DIAMETER, DIAMETER), rel=1e-14)
    assert cell.centres[0] == pytest.approx([DIAMETER / 2, DIAMETER / 2], rel=1e-14)
    assert cell.radii[0] == pytest.approx(DIAMETER / 2, rel=1e-14)
    assert cell.relative_density() == pytest.approx(compact.relative_density(), rel=1e-14)
    assert cell.meta["unit_cell_of"]["n"] == 16 and cell.meta["unit_cell_of"]["rows"] == 4
    assert isinstance(detect_lattice(cell), LatticeInfo)


def test_unit_cell_refuses_hcp_and_random_packings():
    """HCP (its one-disc mirror cell needs quarter discs), box-fitted or mirror-walled, and a
    non-lattice raise SymmetryError, a ValueError naming the reason and the way out."""
    with pytest.raises(SymmetryError, match="quarters; its box-fitted walls.*hcp_mirror"):
        unit_cell(lattice.hcp(20, DIAMETER))
    with pytest.raises(SymmetryError, match="use column_cell"):
        unit_cell(lattice.hcp_mirror(4, 5, DIAMETER))
    p = _shifted(lattice.tetragonal(4, DIAMETER), 0, 0.1)
    with pytest.raises(ValueError, match="not a box-fitted"):
        unit_cell(p)


def test_detects_mirror_hcp():
    """The mirror-walled HCP (4 rows of 5, half discs on the walls) is recognised as HCP with
    variant "mirror walls"; one half disc moved off its site by 10 x the tolerance is not."""
    p = lattice.hcp_mirror(4, 5, DIAMETER)
    info = detect_lattice(p)
    assert info is not None and (info.kind, info.variant) == ("hcp", "mirror walls")
    assert (info.rows, info.columns) == (4, 5)
    centres = p.centres.copy()
    centres[np.flatnonzero(p.cut_sides())[0], 1] += 10 * DEFAULT_TOLERANCE * DIAMETER
    assert detect_lattice(Packing(p.die, centres, p.radii, p.material, p.meta)) is None


def test_column_cell_geometry():
    """Column cells keep the compact's box density (1e-14) and height: the 4 x 4 square
    lattice gives 4 whole discs in a d-wide die; the 4-row mirror HCP gives 4 half discs in a
    d/2-wide mirror-walled die, cut alternately by the right wall (even rows) and the left."""
    square = lattice.tetragonal(16, DIAMETER, material="Cu")
    column = column_cell(square)
    assert column.n_particles == 4 and column.die.width == pytest.approx(DIAMETER, rel=1e-14)
    assert not column.cut_sides().any()
    assert column.relative_density() == pytest.approx(square.relative_density(), rel=1e-14)
    hcp = lattice.hcp_mirror(4, 5, DIAMETER, material="Cu")
    column = column_cell(hcp)
    assert column.die.mirror_walls and column.die.width == pytest.approx(DIAMETER / 2)
    assert column.cut_sides().tolist() == [-1, 1, -1, 1]
    assert column.die.height == hcp.die.height
    assert column.relative_density() == pytest.approx(hcp.relative_density(), rel=1e-14)
    assert column.meta["unit_cell_of"]["variant"] == "mirror walls"


def test_column_cell_refuses_box_fitted_hcp_and_random_packings():
    """The box-fitted HCP has no mirror walls (error names hcp_mirror); a random deposit is no
    lattice."""
    with pytest.raises(SymmetryError, match="hcp_mirror"):
        column_cell(lattice.hcp(20, DIAMETER))
    with pytest.raises(SymmetryError, match="no column cell"):
        column_cell(deposit(monodisperse(16, DIAMETER), width=4 * DIAMETER, seed=1))


# The Cu of cu-packings-2d without a density, as these runs always had it: the implicit
# solver's stabilisation scales with the lumped mass, so the same numbers need the same mass.
CU_WITHOUT_DENSITY = replace(CU, density=None)


def _history(
    packing: Packing, friction: float, fineness: float = 6.0
) -> tuple[np.ndarray, np.ndarray]:
    """(relative density, punch pressure MPa) per increment of h0 / 250, cu-packings-2d Cu.

    Increments of h0 / 250 converge in at most 7 Newton iterations in every run of this file
    (at most 21 with the packing's coordinates perturbed by 1e-13, a stand-in for another
    machine's round-off; max_iterations = 50 leaves room), so no increment is cut back and
    every run takes the same increments on any machine. At h0 / 200 the first contacts of
    the HCP compact cut back an increment on one machine and not on another (29 against 30
    rows). Increments never grow (growth = 1): should one be cut back anyway, every later one
    is half as long, and the run still has a row at each density of a run that was not."""
    increment = packing.die.height / 250
    scene = build_scene(
        "unused.json",
        {"Cu": CU_WITHOUT_DENSITY},
        contact={"friction": friction, "wall_friction": 0.0},
        mesh={"fineness": fineness, "rotation": 0.0},
        loading={"target_density": 0.95, "unload": False},
        solver={
            "kind": "implicit",
            "initial_increment": increment,
            "max_increment": increment,
            "growth": 1.0,
            "max_iterations": 50,
        },
        output={"fields_every": 100000},
    )
    recorder = MemoryRecorder()
    run_compaction(scene, packing, recorder, progress=None)
    return recorder.column("relative_density"), recorder.column("punch_pressure_MPa")


def _pressure_deviation(
    compact: tuple[np.ndarray, np.ndarray], cell: tuple[np.ndarray, np.ndarray], start: float
) -> float:
    """Largest |P_compact / P_cell - 1| over the densities >= ``start`` where both runs have a
    row (to 1e-12; P by np.interp there, so exactly each run's own value).

    Not compared between rows: on these unturned meshes P(rho) rises in steps where contacts
    start vertex against vertex, and linear interpolation across a step errs by up to 17%
    (a run at h0 / 400 sampled at its even against its odd rows). Asserted besides: both runs
    start at the same density (1e-12), and the common densities are more than 10 and no
    further apart than the largest increment of either run (every increment of the coarser
    run is compared)."""
    (rho, p), (rho_cell, p_cell) = compact, cell
    assert rho[0] == pytest.approx(rho_cell[0], abs=1e-12)
    nearest = np.abs(rho[:, None] - rho_cell[None, :]).min(axis=1)
    grid = rho[(nearest <= 1e-12) & (rho >= start)]
    assert grid.size > 10
    gaps = [np.diff(r[r >= start]).max() for r in (rho, rho_cell)]
    assert np.diff(grid).max() <= max(gaps) * (1.0 + 1e-9)
    return float(np.abs(np.interp(grid, rho, p) / np.interp(grid, rho_cell, p_cell) - 1.0).max())


def test_unit_cell_reproduces_frictionless_compact():
    """The 2 x 2 Cu compact between smooth walls and frictionless punches and its unit cell give
    the same punch pressure at every increment from rho = 0.80 to 0.95 within 1e-3.

    Both take increments of h0 / 250 (see _history) and are compared at every density where
    both have a row (_pressure_deviation). By mirror symmetry every disc deforms identically;
    the pressures differ only by solver tolerances (measured 5.0e-4 at the pressure step at rho
    0.822, 4e-5 at 0.95: the Newton tolerance of 1e-5 moves it by a few 1e-4, and the
    pseudo-viscous stabilisation acts on the discs' rigid-body motion, which the stacked compact
    has and the cell has not). Control: with the paper's particle-punch friction mu = 0.2 the
    compact is not a mirror repetition, and its pressure differs from the cell's by more than
    1e-2 (41% measured at rho = 0.95).
    """
    compact = packings.tetragonal(n=4, diameter=DIAMETER, material="Cu")
    cell = _history(unit_cell(compact), 0.0)
    assert _pressure_deviation(_history(compact, 0.0), cell, 0.80) < 1e-3
    assert _pressure_deviation(_history(compact, 0.2), cell, 0.80) > 1e-2


@pytest.mark.parametrize(
    ("compact", "fineness", "start", "tolerance"),
    [
        (lattice.tetragonal(n=4, diameter=DIAMETER, material="Cu"), 6.0, 0.80, 1e-3),
        (lattice.hcp_mirror(2, 2, DIAMETER, material="Cu"), 8.0, 0.86, 2e-3),
    ],
    ids=["tetragonal", "hcp"],
)
def test_column_cell_reproduces_frictional_compact(compact, fineness, start, tolerance):
    """With the paper's particle and punch friction (mu = 0.2, smooth walls) a compact and its
    column cell give the same punch pressure at every increment from rho = 0.80 (tetragonal) or
    0.86 (HCP, rho0 0.83) up to 0.95: the column keeps the punches, and the vertical mirror
    planes are mirror planes of the frictional problem too. Increments of h0 / 250 (see
    _history), compared at every density where both runs have a row (_pressure_deviation).

    Tetragonal (2 x 2, whole discs): within 1e-3 (solver tolerances, as for the unit cell;
    measured 2.4e-4). HCP (2 x 2 mirror-walled, halves of the same O-grid meshes): within 2e-3,
    measured 1.1e-3 at the pressure step at rho 0.862 and 2.9e-4 at 0.95, the contact
    discretisation differing a little: in-row contacts are disc against disc in the compact
    and disc against a wall in the column, and a cut face's corner node presses on a punch with
    a whole node's penalty.
    """
    column = _history(column_cell(compact), 0.2, fineness)
    assert _pressure_deviation(_history(compact, 0.2, fineness), column, start) < tolerance
