"""Ordered packings: densities against the lattice formulas and the paper cu-packings-2d."""

import numpy as np
import pytest

from packings import lattice

SQRT3 = np.sqrt(3.0)


def test_tetragonal_16_is_pi_over_4_exactly():
    """A box-fitted square lattice has rho = pi/4 for any size (formula; round-off 1e-14)."""
    p = lattice.tetragonal(16, 2.0)
    assert p.relative_density() == pytest.approx(np.pi / 4, rel=1e-14)
    assert (p.die.width, p.die.height) == pytest.approx((8.0, 8.0), rel=1e-14)


@pytest.mark.parametrize("rows,columns", [(1, 1), (3, 7), (10, 10)])
def test_tetragonal_rows_columns(rows, columns):
    """Every square lattice: rho = pi/4, N = rows x columns, CN = 4 with walls counted."""
    p = lattice.tetragonal(rows=rows, columns=columns, diameter=1.5)
    assert p.n_particles == rows * columns
    assert p.relative_density() == pytest.approx(np.pi / 4, rel=1e-14)
    assert (p.coordination_numbers() == 4).all()


def test_hcp_density_formula():
    """HCP with r equal rows of c discs: rho = c r pi/4 / ((c + 1/2)(1 + (r-1) sqrt3/2)).

    Geometry: rows offset by d/2 need width (c + 1/2) d; row spacing sqrt3/2 d. Round-off 1e-12.
    """
    p = lattice.hcp(rows=6, columns=8, diameter=1.0)
    expected = 48 * np.pi / 4 / ((8 + 0.5) * (1 + 5 * SQRT3 / 2))
    assert p.relative_density() == pytest.approx(expected, rel=1e-12)


def test_hcp_approaches_ideal_density():
    """rho -> pi/(2 sqrt3) as the lattice grows: the wall losses scale as 1/size (within 3%)."""
    p = lattice.hcp(rows=60, columns=60, diameter=1.0)
    assert p.relative_density() == pytest.approx(np.pi / (2 * SQRT3), rel=0.03)
    assert p.relative_density() < np.pi / (2 * SQRT3)


def test_honeycomb_neighbours_and_ideal_density():
    """Honeycomb: interior discs have exactly 3 touching neighbours; rho -> pi/(3 sqrt3) (3%)."""
    p = lattice.honeycomb(rows=40, columns=45, diameter=1.0)
    pairs = p.touching_pairs()
    cn = np.bincount(pairs.ravel(), minlength=p.n_particles)
    assert cn.max() == 3
    assert np.mean(cn == 3) > 0.9
    assert p.relative_density() == pytest.approx(np.pi / (3 * SQRT3), rel=0.03)


@pytest.mark.parametrize(
    "generator,n,paper,tolerance",
    [
        # tolerances: the gap between the box measure of the wall-fitted lattice and the paper's
        # value, explained in packings/lattice.py's docstring
        (lattice.tetragonal, 16, 0.782, 0.005),
        (lattice.honeycomb, 80, 0.602, 0.006),
    ],
)
def test_paper_cases(generator, n, paper, tolerance):
    """cu-packings-2d cases: box density within the stated tolerance of the paper's value."""
    p = generator(n, 2.0)
    assert p.n_particles == n
    assert abs(p.relative_density() - paper) / paper < tolerance
    p.validate()


def test_hcp_20_box_density_and_paper_gap():
    """HCP N=20: the densest die-like arrangement is 4 rows of 5, rho = 0.7937 (formula).

    The paper's 0.876 exceeds what any box-fitted staggered arrangement of 20 discs reaches; the
    periodic-width figure 0.880 (5 rows of 4 in a 4 d wide box) is within 0.5% of it. Both are
    formulas, checked to round-off.
    """
    p = lattice.hcp(20, 2.0)
    assert (p.meta["settings"]["rows"], p.meta["settings"]["columns"]) == (4, 5)
    assert p.relative_density() == pytest.approx(20 * np.pi / 4 / (5.5 * (1 + 3 * SQRT3 / 2)))
    periodic = 20 * np.pi / 4 / (4 * (1 + 4 * SQRT3 / 2))
    assert abs(periodic - 0.876) / 0.876 < 0.005


@pytest.mark.parametrize("generator", [lattice.tetragonal, lattice.hcp, lattice.honeycomb])
def test_discs_touch_and_fit_the_die(generator):
    """Lattice discs are inside the die, touch it on the left, bottom and top, never overlap."""
    p = generator(24, 1.0).validate()
    gaps = p.wall_gaps()
    assert gaps.min() > -1e-12
    for wall in (0, 2, 3):  # left wall, bottom punch, top punch
        assert gaps[:, wall].min() == pytest.approx(0.0, abs=1e-12)
    _, pair_gaps = p.pair_gaps()
    assert pair_gaps.min() > -1e-12


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"n": 0, "diameter": 1.0}, "n must be a positive integer"),
        ({"n": 4, "diameter": -1.0}, "diameter must be a positive"),
        ({"diameter": 1.0}, "give either n or both rows and columns"),
        ({"n": 4, "diameter": 1.0, "material": ""}, "material must be a non-empty"),
    ],
)
def test_refused_arguments(kwargs, message):
    """Bad lattice arguments raise ValueError naming the problem."""
    with pytest.raises(ValueError, match=message):
        lattice.tetragonal(**kwargs)
