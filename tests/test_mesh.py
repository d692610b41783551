"""Structured O-grid disc meshes (mpfem.mesh.disc)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from mpfem.element.measures import element_measures
from mpfem.element.types import QUAD4
from mpfem.mesh import (
    MeshParameterError,
    corner_scaled_jacobians,
    divisions_for_element_count,
    divisions_for_fineness,
    edge_aspect_ratios,
    element_count,
    node_count,
    structured_unit_disc,
)

FINENESS_SWEEP = [4, 5, 6, 8, 10, 12, 15, 18, 20, 22, 25, 30, 35, 40]


def inscribed_polygon_area(n_sides: int) -> float:
    """Area of the regular n-gon inscribed in the unit circle."""
    return 0.5 * n_sides * np.sin(2.0 * np.pi / n_sides)


@pytest.mark.parametrize("divisions, layers", [(1, 1), (2, 1), (3, 2), (6, 4), (10, 5), (17, 9)])
def test_counts_and_connectivity(divisions, layers):
    """Element/node counts are m^2 + 4mk and (m+1)^2 + 4mk, every node is used, 4m on the circle.

    Exact integer identities of the O-grid topology (Euler: V = E_quads + 1 + n_boundary / 2);
    they prove the index-arithmetic connectivity neither drops nor duplicates a node.
    """
    disc = structured_unit_disc(divisions, layers)
    assert len(disc.elements) == element_count(divisions, layers)
    assert len(disc.nodes) == node_count(divisions, layers)
    assert len(disc.boundary) == 4 * divisions
    assert len(disc.nodes) == len(disc.elements) + 1 + len(disc.boundary) // 2
    assert np.array_equal(np.unique(disc.elements), np.arange(len(disc.nodes)))


def test_papers_element_counts():
    """Target counts of the papers: 132 and 300 exactly, 414 -> 420 (nearest m^2 + 4mk).

    cu-release-2d: 132 elements (m=6, k=4; 145 nodes, the paper has 169: another topology);
    cu-packings-2d: 300 elements and 321 nodes (m=10, k=5), both exact;
    ti64-hvc-2d3d: 414 is not of the form m^2 + 4mk with m even or odd (parity argument), the
    nearest well-shaped count is 420 (m=10, k=8; 441 nodes). Exact integers.
    """
    expected = {132: ((6, 4), 132, 145), 300: ((10, 5), 300, 321), 414: ((10, 8), 420, 441)}
    for target, (divisions, n_elements, n_nodes) in expected.items():
        assert divisions_for_element_count(target) == divisions
        disc = structured_unit_disc(*divisions)
        assert (len(disc.elements), len(disc.nodes)) == (n_elements, n_nodes)


def test_area_equals_inscribed_polygon_and_converges_at_rate_two():
    """Mesh area = inscribed 4m-gon area (round-off), error vs pi falls as h^2 (rate 1.8-2.2).

    Bilinear quads with straight edges and circle nodes uniform in angle cover exactly the
    inscribed polygon, so the area error is pi - (N/2) sin(2 pi / N) ~ (2 pi^3 / 3) / N^2 with
    N = 4m proportional to the fineness: rate 2 (sagitta of each chord ~ h^2). The fitted rate
    over fineness 10..80 deviates from 2 only through rounding m to an integer (m = 5, 10, 20,
    41: slope of log m vs log fineness is 1.01), hence the +-0.2 band.
    """
    finenesses = np.array([10.0, 20.0, 40.0, 80.0])
    errors = []
    for fineness in finenesses:
        disc = structured_unit_disc(*divisions_for_fineness(fineness))
        area = element_measures(QUAD4, disc.nodes, disc.elements).sum()
        assert area == pytest.approx(inscribed_polygon_area(len(disc.boundary)), rel=1e-13)
        errors.append(np.pi - area)
    rate = -np.polyfit(np.log(finenesses), np.log(errors), 1)[0]
    assert 1.8 <= rate <= 2.2


@pytest.mark.parametrize("fineness", FINENESS_SWEEP)
def test_quality_orientation_and_boundary(fineness):
    """Valid, well-shaped, counter-clockwise quads with the boundary loop on the circle.

    - every corner scaled Jacobian > 0.5 (positive: counter-clockwise and convex) and edge aspect
      ratio < 3: the specification's thresholds (measured over fineness 4..40: min 0.79 and
      max 2.1, both at fineness 4 where m = 2; from fineness 8 on: 0.83 and 1.5);
    - boundary nodes on the unit circle to 1e-12 (they are cos/sin of their angle: round-off);
    - boundary loop signed area > 0 and equal to the summed element areas to 1e-13 relative
      (the quads tile the polygon exactly; round-off of a few hundred terms);
    - no coincident nodes: nearest-neighbour distance > 0.3 d / fineness (measured 0.6-0.73;
      a duplicated node would give 0).
    """
    disc = structured_unit_disc(*divisions_for_fineness(fineness))
    assert corner_scaled_jacobians(disc.nodes, disc.elements).min() > 0.5
    assert edge_aspect_ratios(disc.nodes, disc.elements).max() < 3.0
    radius = np.linalg.norm(disc.nodes[disc.boundary], axis=1)
    assert np.abs(radius - 1.0).max() < 1e-12
    x, y = disc.nodes[disc.boundary].T
    loop_area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert loop_area > 0.0
    assert loop_area == pytest.approx(
        element_measures(QUAD4, disc.nodes, disc.elements).sum(), 1e-13
    )
    nearest = cKDTree(disc.nodes).query(disc.nodes, k=2)[0][:, 1].min()
    assert nearest > 0.3 * 2.0 / fineness


def test_typical_edge_length_follows_fineness():
    """Mean edge length = d / fineness within 20 % for fineness 4..40 (measured 0.89-1.00).

    m = fineness sqrt(pi/12) is rounded to an integer (m >= 2 here), which alone moves the size
    by up to 1 / (2m) = 25 % at m = 2 and under 5 % from m = 10; the band states what "typical"
    means, not a fit.
    """
    for fineness in FINENESS_SWEEP:
        disc = structured_unit_disc(*divisions_for_fineness(fineness))
        corners = disc.nodes[disc.elements]
        edges = np.linalg.norm(np.roll(corners, -1, axis=1) - corners, axis=-1)
        assert 0.8 <= edges.mean() * fineness / 2.0 <= 1.2


def test_element_count_grows_with_fineness():
    """Element count is non-decreasing in fineness over 2..200 (monotone knob; exact integers)."""
    counts = [element_count(*divisions_for_fineness(f)) for f in np.linspace(2.0, 200.0, 400)]
    assert np.all(np.diff(counts) >= 0)


def test_deterministic():
    """Rebuilding with the cache cleared gives bit-identical arrays (no randomness, no merging)."""
    first = structured_unit_disc(9, 5)
    structured_unit_disc.cache_clear()
    second = structured_unit_disc(9, 5)
    assert first is not second
    for name in ("nodes", "elements", "boundary"):
        assert np.array_equal(getattr(first, name), getattr(second, name))


def test_cached_arrays_are_read_only():
    """The shared unit mesh cannot be modified by a caller (it is reused for every particle)."""
    disc = structured_unit_disc(4, 2)
    with pytest.raises(ValueError):
        disc.nodes[0, 0] = 1.0


@pytest.mark.parametrize(
    "call",
    [
        lambda: structured_unit_disc(0, 1),
        lambda: structured_unit_disc(3, 1.5),
        lambda: divisions_for_element_count(0),
        lambda: divisions_for_element_count(12.5),
        lambda: divisions_for_fineness(-1.0),
        lambda: divisions_for_fineness(float("nan")),
    ],
)
def test_bad_parameters_raise(call):
    """Invalid divisions, counts or fineness raise MeshParameterError (a ValueError)."""
    with pytest.raises(MeshParameterError):
        call()


@pytest.mark.parametrize("fineness", [2.0, 2.9, 3.0, 4.0, 5.0, 8.0, 20.0])
def test_area_loss_is_the_inscribed_polygon_loss(fineness):
    """structured_area_loss is the meshed unit disc's loss 1 - area / pi to round-off (1e-12):
    the mesh of fineness f is exactly the inscribed 4 m-gon, m = divisions_for_fineness(f)."""
    from mpfem.mesh.disc import structured_area_loss

    m, k = divisions_for_fineness(fineness)
    unit = structured_unit_disc(m, k)
    meshed = element_measures(QUAD4, unit.nodes, unit.elements).sum()
    assert structured_area_loss(fineness) == pytest.approx(1.0 - meshed / np.pi, abs=1e-12)
    assert meshed == pytest.approx(inscribed_polygon_area(4 * m), rel=1e-12)


def test_meshes_that_lose_too_much_disc_area_are_refused():
    """Fineness 2 meshes a disc as the square (m = 1): it loses 36.3% of the disc area, above
    MAX_AREA_LOSS (12%), and mesh_packing refuses it naming the fineness, the loss and the
    smallest allowed fineness, 2.94 (m = 2 from fineness 1.5 / sqrt(pi / 12) = 2.932 on);
    fineness 2.94 meshes (the octagon, 9.97%), as does the tests' fineness 4."""
    import packings
    from mpfem.mesh import mesh_packing
    from mpfem.mesh.disc import MAX_AREA_LOSS, smallest_structured_fineness

    assert MAX_AREA_LOSS == 0.12
    assert smallest_structured_fineness() == pytest.approx(1.5 / np.sqrt(np.pi / 12.0))
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    with pytest.raises(
        MeshParameterError,
        match=r"fineness 2 \(structured\) meshes each disc as a 4-sided polygon that loses "
        r"36\.3% of the disc area \(at most 12%\); the smallest allowed structured fineness is "
        r"2\.94",
    ):
        mesh_packing(packing, fineness=2.0)
    with pytest.raises(MeshParameterError, match=r"\(m, k\) = \(1, 1\) .* 36\.3%"):
        mesh_packing(packing, divisions=(1, 1))
    for fineness in (2.94, 4.0):
        mesh = mesh_packing(packing, fineness=fineness)
        assert 1.0 - mesh.body_areas() / np.pi == pytest.approx(0.0997, abs=1e-4)
