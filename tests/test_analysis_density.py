"""Layer and wall-zone densities by exact clipping of quads; the clipping kernel vs its twin."""

import numpy as np
import pytest
from analysis_twin import clipped_area_twin, lattice_snapshot

from mpfem.analysis import (
    AnalysisError,
    clipped_quad_areas,
    layer_densities,
    pressure_at_density,
    solid_area_in_box,
    wall_zone_densities,
)


def test_layers_of_a_uniform_lattice_are_equal():
    """6 x 4 square lattice in an 8 x 12 mm die: each third holds exactly two rows, so the
    bottom, middle and top densities equal the whole compact's (solid / die area), 1e-12."""
    snapshot, mesh, _ = lattice_snapshot(rows=6, columns=4)
    layers = layer_densities(snapshot)
    overall = mesh.body_areas().sum() / (8.0 * 12.0)
    np.testing.assert_allclose(layers.density, overall, rtol=1e-12)
    assert layers.names == ("bottom", "middle", "top")
    np.testing.assert_allclose(layers.bounds, [0.0, 4.0, 8.0, 12.0])


def test_layers_of_a_lattice_cut_through_rows_follow_the_disc_caps():
    """4 x 4 lattice cut in thirds (8/3 mm bands): bottom = top by symmetry (1e-12), and the
    three bands add up to the total solid (1e-12): band areas partition the compact."""
    snapshot, mesh, _ = lattice_snapshot()
    layers = layer_densities(snapshot)
    assert layers.density[0] == pytest.approx(layers.density[2], rel=1e-12)
    band = 8.0 * 8.0 / 3.0
    assert np.sum(layers.density * band) == pytest.approx(mesh.body_areas().sum(), rel=1e-12)


def test_wall_zone_of_one_column_equals_the_interior():
    """4 columns, zone width one diameter (2 mm): near-wall and interior strips hold whole
    columns, so both densities equal the overall one (1e-12)."""
    snapshot, mesh, _ = lattice_snapshot()
    zones = wall_zone_densities(snapshot, zone_width=2.0)
    overall = mesh.body_areas().sum() / 64.0
    assert zones.near_wall == pytest.approx(overall, rel=1e-12)
    assert zones.far_from_wall == pytest.approx(overall, rel=1e-12)
    with pytest.raises(AnalysisError, match="zone_width"):
        wall_zone_densities(snapshot, zone_width=5.0)


def test_clipping_kernel_matches_slice_integration_twin():
    """Randomly distorted convex quads clipped to a box: the kernel's areas equal the slice-
    integration twin's (independent method) to 1e-12 mm^2, for boxes cutting, holding and
    missing quads."""
    rng = np.random.default_rng(4)
    base = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    quads = np.arange(4 * 40).reshape(40, 4)
    nodes = np.concatenate(
        [
            base * rng.uniform(0.5, 1.5) + rng.uniform(-1, 1, 2) + rng.uniform(-0.2, 0.2, (4, 2))
            for _ in range(40)
        ]
    )
    for box in ((-0.3, 0.4, -0.5, 0.7), (-5.0, 5.0, -5.0, 5.0), (3.0, 4.0, 3.0, 4.0)):
        out = np.zeros(40)
        clipped_quad_areas(nodes, quads, np.array(box), out)
        twin = [clipped_area_twin(nodes[q], box) for q in quads]
        np.testing.assert_allclose(out, twin, atol=1e-12)


def test_box_around_everything_holds_all_solid():
    """A box containing the die holds the whole meshed area (1e-12); a reversed box is refused."""
    snapshot, mesh, _ = lattice_snapshot()
    total = solid_area_in_box(snapshot, (-1.0, 9.0, -1.0, 9.0))
    assert total == pytest.approx(mesh.body_areas().sum(), rel=1e-12)
    with pytest.raises(AnalysisError, match="box"):
        solid_area_in_box(snapshot, (1.0, 0.0, 0.0, 1.0))


def test_pressure_at_density_against_hand_interpolation():
    """Values worked by hand on a four-row curve: rho 0.80 lies a quarter of the way from
    0.78 to 0.86 (P 30 -> 90: 45 MPa), rho 0.90 four sevenths from 0.86 to 0.93 (P 90 -> 200:
    90 + 440/7 MPa); a level at the first row gives its pressure, one below the first row None
    (or the first row's value with started_above="first"), one above the last None. rel 1e-12
    covers the few roundings of the interpolation (1e-16 each)."""
    rho = np.array([0.70, 0.78, 0.86, 0.93])
    pressure = np.array([10.0, 30.0, 90.0, 200.0])
    p080, p090, p070, p065, p095 = pressure_at_density(
        rho, pressure, [0.80, 0.90, 0.70, 0.65, 0.95]
    )
    assert p080 == pytest.approx(45.0, rel=1e-12)
    assert p090 == pytest.approx(90.0 + 440.0 / 7.0, rel=1e-12)
    assert (p070, p065, p095) == (10.0, None, None)
    assert pressure_at_density(rho, pressure, [0.65], started_above="first") == [10.0]
    # another quantity on the same rows: true strain 0, 0.1, 0.2, 0.3 reads 0.125 at rho 0.80
    strain = pressure_at_density(rho, np.array([0.0, 0.1, 0.2, 0.3]), [0.80])[0]
    assert strain == pytest.approx(0.125, rel=1e-12)


def test_pressure_at_density_takes_the_first_crossing_and_the_tolerance():
    """A curve that falls back (0.85 -> 0.82, an unloading wiggle) is read at its first
    crossing of 0.84: 14/15 of the way from row 0 to 1 (P 0 -> 150: 140 MPa), not later. A last
    row 1e-12 short of the level counts as reaching it within tolerance 1e-9 (its pressure, the
    weight capped at 1), and is None without. Bad arrays and options are refused by name."""
    rho = np.array([0.70, 0.85, 0.82, 0.90])
    pressure = np.array([0.0, 150.0, 100.0, 400.0])
    assert pressure_at_density(rho, pressure, [0.84])[0] == pytest.approx(140.0, rel=1e-12)
    short = np.array([0.80, 0.95 - 1e-12])
    assert pressure_at_density(short, np.array([1.0, 2.0]), [0.95], tolerance=1e-9) == [2.0]
    assert pressure_at_density(short, np.array([1.0, 2.0]), [0.95]) == [None]
    with pytest.raises(ValueError, match="one length"):
        pressure_at_density(rho, pressure[:3], [0.8])
    with pytest.raises(ValueError, match="started_above"):
        pressure_at_density(rho, pressure, [0.8], started_above="last")
    with pytest.raises(ValueError, match="tolerance"):
        pressure_at_density(rho, pressure, [0.8], tolerance=-1.0)
