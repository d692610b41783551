"""Ordered packings: densities against the lattice formulas and the paper cu-packings-2d."""

import numpy as np
import pytest

import packings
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


# ---- the candidate search against its slow twin ---------------------------------------------
# The generators count the discs of every (rows, columns) shape without building it and build
# only the shapes of n discs; the twin below is the search as first written, building every
# shape. Same candidates in the same order give the same packing, byte for byte.


def _twin_shapes(n, sites_per_disc):
    for r in range(1, n + 1):
        estimate = n * sites_per_disc / r
        for c in range(max(1, int(estimate) - 2), int(estimate) + 3):
            yield r, c


def _twin_tetragonal(n):
    for r, c in _twin_shapes(n, 1.0):
        i, j = np.meshgrid(np.arange(c), np.arange(r))
        yield lattice._Candidate(
            r, c, "square", np.column_stack([i.ravel() + 0.5, j.ravel() + 0.5])
        )


def _twin_hcp(n):
    for r, c in _twin_shapes(n, 1.0):
        for variant in ("equal rows", "alternating rows"):
            if variant == "alternating rows" and (c < 2 or r < 2):
                continue
            centres = []
            for j in range(r):
                count = c - 1 if variant == "alternating rows" and j % 2 else c
                x = np.arange(count) + 0.5 + 0.5 * (j % 2)
                centres.append(np.column_stack([x, np.full(count, 0.5 + j * SQRT3 / 2)]))
            yield lattice._Candidate(r, c, variant, np.vstack(centres))


def _twin_honeycomb(n, rows=None, columns=None):
    shapes = _twin_shapes(n, 1.5) if n is not None else [(rows, columns)]
    for r, c in shapes:
        j, i = np.divmod(np.arange(r * c), c)
        for parity in (0, 1):
            x = i + 0.5 * ((j + parity) % 2)
            a = np.rint(x - 0.5 * j).astype(int)
            for phase in range(3):
                keep = (a - j - phase) % 3 != 0
                if not keep.any():
                    continue
                pts = np.column_stack([x[keep], j[keep] * SQRT3 / 2])
                for variant, p in (("horizontal rows", pts), ("vertical rows", pts[:, ::-1])):
                    p = p - p.min(axis=0) + 0.5
                    yield lattice._Candidate(r, c, f"{variant}, empty-site phase {phase}", p)


TWINS = {
    "tetragonal": _twin_tetragonal,
    "hcp": _twin_hcp,
    "honeycomb": _twin_honeycomb,
}


@pytest.mark.parametrize("kind", sorted(TWINS))
def test_candidate_search_matches_its_slow_twin(kind):
    """For n = 1..30 and three larger n, each generator writes the same bytes as the search that
    builds every shape (or refuses the same n); so counting before building changes nothing.
    (Checked once by hand for n = 1..160, 360, 720, 997, 1000 and eight rows x columns.)"""
    for n in [*range(1, 31), 48, 97, 144]:
        try:
            expected = packings.io.dumps(
                lattice._build(kind, TWINS[kind], n, 2.0, None, None, "Cu")
            )
        except ValueError as error:
            with pytest.raises(ValueError, match=str(error)):
                getattr(lattice, kind)(n, 2.0, material="Cu")
            continue
        assert packings.io.dumps(getattr(lattice, kind)(n, 2.0, material="Cu")) == expected, n


def test_honeycomb_counts_match_built_candidates():
    """The honeycomb disc count of every shape up to 40 x 40, each parity and empty-site phase,
    equals the number of sites its built candidate keeps (the 6-site, 12-row period holds)."""
    rows, columns = np.divmod(np.arange(40 * 40), 40)
    rows, columns = rows + 1, columns + 1
    for parity in (0, 1):
        for phase in range(3):
            counts = lattice._honeycomb_counts(rows, columns, parity, phase)
            for r, c, count in zip(rows, columns, counts, strict=True):
                j, i = np.divmod(np.arange(r * c), c)
                x = i + 0.5 * ((j + parity) % 2)
                a = np.rint(x - 0.5 * j).astype(int)
                assert count == np.count_nonzero((a - j - phase) % 3 != 0), (r, c, parity, phase)


@pytest.mark.parametrize("kind", sorted(TWINS))
def test_search_builds_only_shapes_of_n_discs(kind, monkeypatch):
    """Near-linear search: for n = 10^4 a generator makes only candidates of exactly n discs,
    at most 400 of them, and builds the centres of the chosen one alone where it can count and
    measure without them (honeycomb); the first search built all 5 n = 50,000 shapes, each of
    about n discs: quadratic."""
    made, built = [], []
    original = lattice._Candidate.__init__

    def counting(self, *args, **kwargs):
        original(self, *args, **kwargs)
        made.append(self.n_discs)

    monkeypatch.setattr(lattice._Candidate, "__init__", counting)
    monkeypatch.setattr(
        lattice, "_honeycomb_centres", lambda *a: built.append(1) or honeycomb_centres(*a)
    )
    getattr(lattice, kind)(10_000, 1.0)
    assert made and set(made) == {10_000}
    assert len(made) <= 400
    assert len(built) == (1 if kind == "honeycomb" else 0)


honeycomb_centres = lattice._honeycomb_centres


@pytest.mark.parametrize(
    "kwargs",
    [{"n": 10**12}, {"rows": 10**6, "columns": 10**6}, {"n": lattice.MAX_LATTICE_DISCS + 1}],
)
def test_absurd_sizes_are_refused_before_allocating(kwargs):
    """More than MAX_LATTICE_DISCS discs: a ValueError naming the memory estimate (about 1 kB a
    disc) and the limit, raised before any array is made (no MemoryError, instantly)."""
    for generator in (lattice.tetragonal, lattice.hcp, lattice.honeycomb):
        with pytest.raises(ValueError, match=r"would need about .* of memory.*the limit is 1e\+07"):
            generator(diameter=1.0, **kwargs)
    if "rows" in kwargs:
        with pytest.raises(ValueError, match="would need about 1.4e\\+03 TB"):
            lattice.hcp_mirror(diameter=1.0, **kwargs)
