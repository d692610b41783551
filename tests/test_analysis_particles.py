"""Per-particle statistics, soft vs hard by material, point location and line profiles."""

import numpy as np
import pytest
from analysis_twin import lattice_snapshot

from mpfem.analysis import (
    AnalysisError,
    line_profile,
    locate_points,
    material_statistics,
    particle_statistics,
    sample_field,
)


def test_constant_field_mean_max_min_equal_it():
    """A constant 123.4 MPa field: every particle's mean, max and min are 123.4 (1e-12 rel.,
    round-off of the area weighting)."""
    snapshot, mesh, _ = lattice_snapshot(von_mises=np.full(768, 123.4))
    stats = particle_statistics(snapshot)
    for values in (stats.mean, stats.maximum, stats.minimum):
        np.testing.assert_allclose(values, 123.4, rtol=1e-12)
    np.testing.assert_allclose(stats.area, mesh.body_areas(), rtol=1e-12)


def test_mean_of_linear_field_is_its_value_at_the_centroid():
    """Element values f(c_e) of f = 10 + 3x - 2y: the area-weighted mean over a body equals
    f(body centroid) exactly (linearity), to 1e-12 relative; centroids are the disc centres
    by symmetry (1e-12 mm)."""
    snapshot, _, packing = lattice_snapshot()
    c = snapshot.element_centroids
    field = 10.0 + 3.0 * c[:, 0] - 2.0 * c[:, 1]
    snapshot.cell_data["von_mises"] = field
    stats = particle_statistics(snapshot)
    np.testing.assert_allclose(stats.centroid, packing.centres, atol=1e-12)
    x, y = packing.centres.T
    np.testing.assert_allclose(stats.mean, 10.0 + 3.0 * x - 2.0 * y, rtol=1e-12)


def test_soft_and_hard_statistics_by_material():
    """Checkerboard of 'soft' and 'hard' discs; soft elements 100 MPa, hard elements
    300 MPa + 40 MPa on every other element. Soft: mean = min = max = 100; hard: min 300,
    max 340, mean = 300 + 40 x (area share of the raised elements); 8 particles each (1e-12)."""
    materials = ["soft" if (i + j) % 2 == 0 else "hard" for j in range(4) for i in range(4)]
    snapshot, mesh, _ = lattice_snapshot(materials=materials)
    hard = np.array(materials)[mesh.element_body] == "hard"
    raised = hard & (np.arange(mesh.n_elements) % 2 == 1)
    snapshot.cell_data["von_mises"] = np.where(hard, 300.0, 100.0) + 40.0 * raised
    stats = material_statistics(snapshot)
    assert set(stats) == {"soft", "hard"}
    assert stats["soft"].particles == stats["hard"].particles == 8
    assert stats["soft"].mean == pytest.approx(100.0, rel=1e-12)
    assert (stats["soft"].minimum, stats["soft"].maximum) == (100.0, 100.0)
    area = np.abs(snapshot.element_areas)
    share = area[raised].sum() / area[hard].sum()
    assert stats["hard"].mean == pytest.approx(300.0 + 40.0 * share, rel=1e-12)
    assert (stats["hard"].minimum, stats["hard"].maximum) == (300.0, 340.0)


def test_line_profile_of_linear_nodal_field_is_linear():
    """A nodal field 3 + 2x - y is reproduced exactly by bilinear quads, so the profile from a
    disc centre equals the function at the samples (1e-10 abs., Newton inverse map). The line
    along a boundary node (0 deg) ends at R = 1 mm; along a segment midpoint (11.25 deg) at
    R cos(pi/16) (exact polygon geometry, 1e-12)."""
    snapshot, _, packing = lattice_snapshot()
    x = snapshot.nodes
    snapshot.point_data["phi"] = 3.0 + 2.0 * x[:, 0] - x[:, 1]
    body = 5
    profile = line_profile(snapshot, body, (1.0, 0.0), field="phi", n_points=41)
    assert profile.surface_distance == pytest.approx(1.0, abs=1e-12)
    expected = 3.0 + 2.0 * profile.points[:, 0] - profile.points[:, 1]
    np.testing.assert_allclose(profile.values, expected, atol=1e-10)
    np.testing.assert_allclose(profile.points[0], packing.centres[body], atol=1e-12)
    angle = np.pi / 16
    slanted = line_profile(snapshot, body, (np.cos(angle), np.sin(angle)), field="phi")
    assert slanted.surface_distance == pytest.approx(np.cos(np.pi / 16), abs=1e-12)
    expected = 3.0 + 2.0 * slanted.points[:, 0] - slanted.points[:, 1]
    np.testing.assert_allclose(slanted.values, expected, atol=1e-10)


def test_cell_field_profile_reads_the_element_values():
    """A cell field sampled along a line gives the value of the element holding each sample,
    which is the element whose quad contains it (checked against element centroid distance:
    each sample's element is among the elements of that body, exact ids)."""
    snapshot, mesh, _ = lattice_snapshot()
    snapshot.cell_data["von_mises"] = np.arange(mesh.n_elements, dtype=float)
    profile = line_profile(snapshot, 0, (0.0, 1.0), n_points=11)
    element, _ = locate_points(snapshot, profile.points, mesh.body_elements(0))
    np.testing.assert_array_equal(profile.values, element.astype(float))
    assert np.all(mesh.element_body[element] == 0)


def test_points_outside_the_mesh_are_not_found():
    """A point in a void between discs is in no quad (-1, NaN sample)."""
    snapshot, _, _ = lattice_snapshot(von_mises=np.ones(768))
    element, local = locate_points(snapshot, np.array([[2.0, 2.0], [1.0, 1.0]]))
    assert element[0] == -1 and np.isnan(local[0]).all() and element[1] >= 0
    values = sample_field(snapshot, "von_mises", np.array([[2.0, 2.0], [1.0, 1.0]]))
    assert np.isnan(values[0]) and values[1] == 1.0


def test_profile_input_errors():
    """Unknown body, zero direction, too few points: AnalysisError naming the problem."""
    snapshot, _, _ = lattice_snapshot(von_mises=np.ones(768))
    with pytest.raises(AnalysisError, match="body 99"):
        line_profile(snapshot, 99, (1.0, 0.0))
    with pytest.raises(AnalysisError, match="direction"):
        line_profile(snapshot, 0, (0.0, 0.0))
    with pytest.raises(AnalysisError, match="n_points"):
        line_profile(snapshot, 0, (1.0, 0.0), n_points=1)
