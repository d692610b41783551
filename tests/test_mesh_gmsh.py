"""gmsh recombined quadrilateral disc meshes (mpfem.mesh.gmsh_disc)."""

import gmsh
import numpy as np
import pytest
from scipy.spatial import cKDTree

from mpfem.element.measures import element_measures
from mpfem.element.types import QUAD4
from mpfem.mesh import (
    MeshParameterError,
    corner_scaled_jacobians,
    edge_aspect_ratios,
)
from mpfem.mesh.gmsh_disc import gmsh_unit_disc


def test_area_equals_inscribed_polygon_and_converges_at_rate_two():
    """Mesh area = inscribed n-gon area (round-off); error vs pi falls as h^2 (rate 1.8-2.2).

    gmsh divides the circle uniformly (n nodes) and straight-edged quads tile the inscribed
    polygon exactly, so the error is pi - (n/2) sin(2 pi / n) ~ (2 pi^3 / 3) / n^2 (chord
    sagitta ~ h^2). n ~ pi x fineness rounded up by gmsh (26, 52, 102 for fineness 8, 16, 32),
    which lowers the fitted slope slightly (measured 1.97); the band is +-0.2.
    """
    finenesses = np.array([8.0, 16.0, 32.0])
    errors = []
    for fineness in finenesses:
        disc = gmsh_unit_disc(float(fineness))
        n = len(disc.boundary)
        area = element_measures(QUAD4, disc.nodes, disc.elements).sum()
        assert area == pytest.approx(0.5 * n * np.sin(2.0 * np.pi / n), rel=1e-13)
        errors.append(np.pi - area)
    rate = -np.polyfit(np.log(finenesses), np.log(errors), 1)[0]
    assert 1.8 <= rate <= 2.2


@pytest.mark.parametrize("fineness", [8.0, 8.785731370626133, 12.0, 16.0, 22.0, 30.0, 40.0])
def test_quality_orientation_and_boundary(fineness):
    """gmsh quads are counter-clockwise and well shaped; boundary on the circle, one loop.

    - corner scaled Jacobian > 0.5 (specification threshold) and edge aspect ratio < 5 (gmsh
      meshes are less regular than the O-grid; over 330 finenesses in [8, 40] the measured
      extremes are 0.57 and 4.1). Fineness 8.7857... is one where gmsh leaves a quad with two
      boundary edges (scaled Jacobian 0.22 before the repair in gmsh_disc);
    - boundary nodes on the unit circle to 1e-12 (projected: round-off);
    - boundary loop area > 0 and equal to the element-area sum to 1e-13 relative (exact tiling);
    - every node used; nearest-neighbour distance > 0.3 d / fineness (measured 0.48-0.58).
    """
    disc = gmsh_unit_disc(fineness)
    assert corner_scaled_jacobians(disc.nodes, disc.elements).min() > 0.5
    assert edge_aspect_ratios(disc.nodes, disc.elements).max() < 5.0
    assert np.abs(np.linalg.norm(disc.nodes[disc.boundary], axis=1) - 1.0).max() < 1e-12
    x, y = disc.nodes[disc.boundary].T
    loop_area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert loop_area > 0.0
    assert loop_area == pytest.approx(
        element_measures(QUAD4, disc.nodes, disc.elements).sum(), 1e-13
    )
    assert np.array_equal(np.unique(disc.elements), np.arange(len(disc.nodes)))
    nearest = cKDTree(disc.nodes).query(disc.nodes, k=2)[0][:, 1].min()
    assert nearest > 0.3 * 2.0 / fineness


def test_typical_edge_length_follows_fineness():
    """Mean edge length = d / fineness within 20 % (measured 0.86-0.94 for fineness 8..40).

    gmsh's size is a target for the triangle edges before recombination; "typical" is this band.
    """
    for fineness in (8.0, 16.0, 22.0, 32.0):
        disc = gmsh_unit_disc(fineness)
        corners = disc.nodes[disc.elements]
        edges = np.linalg.norm(np.roll(corners, -1, axis=1) - corners, axis=-1)
        assert 0.8 <= edges.mean() * fineness / 2.0 <= 1.2


def test_subdivided_mesh_is_valid():
    """subdivide=True (mesh at 2h, split every element) gives valid all-quad meshes.

    Counter-clockwise with scaled Jacobian > 0.5 (measured 0.72 at fineness 20), boundary one
    loop on the circle to 1e-12.
    """
    disc = gmsh_unit_disc(20.0, subdivide=True)
    assert corner_scaled_jacobians(disc.nodes, disc.elements).min() > 0.5
    assert np.abs(np.linalg.norm(disc.nodes[disc.boundary], axis=1) - 1.0).max() < 1e-12


def test_cached_and_deterministic():
    """Repeated calls share one cached mesh; a fresh gmsh run reproduces it bit for bit."""
    first = gmsh_unit_disc(11.0)
    assert gmsh_unit_disc(11.0) is first
    gmsh_unit_disc.cache_clear()
    second = gmsh_unit_disc(11.0)
    assert second is not first
    for name in ("nodes", "elements", "boundary"):
        assert np.array_equal(getattr(first, name), getattr(second, name))


def test_existing_gmsh_session_is_left_as_found():
    """Inside a caller's gmsh session: the session stays open and its options come back."""
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("Mesh.Algorithm", 5)
        gmsh_unit_disc(13.0)
        assert gmsh.isInitialized()
        assert gmsh.option.getNumber("Mesh.Algorithm") == 5
    finally:
        gmsh.finalize()
    assert not gmsh.isInitialized()


@pytest.mark.parametrize("fineness", [0.0, -3.0, float("inf")])
def test_bad_fineness_raises(fineness):
    """A non-positive or infinite fineness raises MeshParameterError before gmsh runs."""
    with pytest.raises(MeshParameterError):
        gmsh_unit_disc(fineness)


def test_triangles_left_by_blossom_fall_back_to_subdivision():
    """At fineness 4.602... Blossom leaves 2 triangles; the fallback still returns valid quads.

    The mesh is then built at twice the size with every element split: all elements are
    counter-clockwise quads (every corner scaled Jacobian > 0) and the boundary is one loop on
    the circle to 1e-12.
    """
    disc = gmsh_unit_disc(4.602021578873575)
    assert disc.elements.shape[1] == 4
    assert corner_scaled_jacobians(disc.nodes, disc.elements).min() > 0.0
    assert np.abs(np.linalg.norm(disc.nodes[disc.boundary], axis=1) - 1.0).max() < 1e-12
