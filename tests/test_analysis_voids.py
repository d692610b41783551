"""Voids by rasterisation: known void areas and counts; the raster kernel vs its twin."""

import numpy as np
import pytest
from analysis_twin import grid_body, lattice_snapshot, raster_twin

import packings
from mpfem.analysis import Snapshot, find_voids, solid_mask
from mpfem.analysis.voids import _rasterise_quads
from mpfem.mesh import mesh_packing


def test_single_square_void_area():
    """A 4 x 4 mm block with a 1 x 1 mm square hole, filling the die: one void of area 1 mm^2
    within perimeter x pixel = 4 x 0.043 mm^2 (the rasterisation bound; the hole's sides do
    not fall on pixel edges or centres, so the error is not zero by alignment)."""
    nodes, quads = grid_body(8, 8, 0.5, removed=[(3, 3), (4, 3), (3, 4), (4, 4)])
    snapshot = Snapshot(
        0.0,
        nodes,
        quads,
        np.zeros(len(quads)),
        np.zeros(len(quads)),
        die_width=4.0,
        cavity_height=4.0,
    )
    voids = find_voids(snapshot, pixel_size=0.043)
    assert voids.count == 1
    assert voids.areas[0] == pytest.approx(1.0, abs=4.0 * 0.043)
    np.testing.assert_allclose(voids.centroids[0], [2.0, 2.0], atol=0.043)
    assert voids.largest_area == voids.areas[0]


def test_lattice_voids_are_sealed_at_point_contacts():
    """4 x 4 square lattice: 9 inner voids, 12 wall voids, 4 corner voids = 25 (exact), the
    discs touching at single points. Inner void area 4 - A_disc, wall void 2 - A/2, corner
    1 - A/4 (A the 16-gon area), each within its perimeter x pixel; the porosity equals
    1 - solid / die area within the total perimeter x pixel / die area."""
    snapshot, mesh, _ = lattice_snapshot()
    voids = find_voids(snapshot)
    h = max(voids.pixel_size)
    assert voids.count == 25
    disc = mesh.body_areas()[0]
    perimeter = 16 * 2.0 * np.sin(np.pi / 16)
    areas = np.sort(voids.areas)
    expected = np.sort([4 - disc] * 9 + [2 - disc / 2] * 12 + [1 - disc / 4] * 4)
    bound = np.sort([perimeter] * 9 + [perimeter / 2 + 2] * 12 + [perimeter / 4 + 2] * 4) * h
    assert np.all(np.abs(areas - expected) <= bound)
    porosity = 1.0 - mesh.body_areas().sum() / 64.0
    assert voids.porosity == pytest.approx(porosity, abs=(16 * perimeter + 32) * h / 64)


def test_raster_kernel_matches_crossing_number_twin():
    """Centre raster of a randomly perturbed lattice mesh equals the crossing-number twin pixel
    for pixel (exact: perturbation keeps centres off edges); the overlap raster contains it and
    stays within one pixel of it (8-neighbour dilation)."""
    from scipy import ndimage

    snapshot, mesh, _ = lattice_snapshot(rows=2, columns=2)
    rng = np.random.default_rng(7)
    nodes = snapshot.nodes + rng.uniform(-0.01, 0.01, snapshot.nodes.shape)
    pixel, nx, ny = 0.053, 76, 76
    mask = np.zeros((ny, nx), dtype=np.bool_)
    _rasterise_quads(nodes, mesh.elements, pixel, pixel, False, mask)
    np.testing.assert_array_equal(mask, raster_twin(nodes, mesh.elements, pixel, nx, ny))
    perturbed = Snapshot(
        0.0,
        nodes,
        mesh.elements,
        mesh.element_body,
        mesh.element_material,
        die_width=nx * pixel,
        cavity_height=ny * pixel,
    )
    overlap = solid_mask(perturbed, pixel, overlap=True)
    assert np.all(overlap >= mask)
    assert np.all(overlap <= ndimage.binary_dilation(mask, np.ones((3, 3), dtype=bool)))


@pytest.mark.parametrize("fineness", [8, 20])
def test_hcp_void_count_does_not_depend_on_the_mesh(fineness):
    """HCP, 4 rows of 5 discs (d = 1 mm) in a 5.5 mm die, all contacts points: 3 x 8
    interstices between rows, 4 + 4 pockets along the punches, 3 + 3 at the side walls
    (counted by hand) = 38 voids (exact), at fineness 8 and 20 alike: the facet pockets along
    the cusps of the voids are not counted as voids of their own."""
    packing = packings.hcp(n=20, diameter=1.0)
    mesh = mesh_packing(packing, fineness=fineness)
    snapshot = Snapshot(
        0.0,
        mesh.nodes,
        mesh.elements,
        mesh.element_body,
        mesh.element_material,
        die_width=packing.die.width,
        cavity_height=packing.die.height,
    )
    assert find_voids(snapshot).count == 38
