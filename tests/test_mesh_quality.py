"""Quad quality measures and topology helpers (mpfem.mesh.quality, mpfem.mesh.topology)."""

import numpy as np
import pytest

from mpfem.element.measures import element_measures
from mpfem.element.types import QUAD4
from mpfem.mesh import (
    MeshTopologyError,
    boundary_loop,
    corner_scaled_jacobians,
    edge_aspect_ratios,
    orient_counter_clockwise,
)


def test_scaled_jacobian_and_aspect_ratio_of_known_shapes():
    """Analytic values to 1e-14: rectangle 2x1 -> SJ 1, aspect 2; 60-degree rhombus -> SJ sin 60.

    A clockwise square has SJ -1 at every corner (inverted), and a dart (re-entrant corner) has a
    negative corner. Round-off only.
    """
    rectangle = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]
    side = np.array([np.cos(np.pi / 3.0), np.sin(np.pi / 3.0)])
    rhombus = [[0.0, 0.0], [1.0, 0.0], [1.0 + side[0], side[1]], side.tolist()]
    dart = [[0.0, 0.0], [2.0, 1.0], [0.0, 2.0], [0.5, 1.0]]  # corner 3 re-entrant
    nodes = np.array(rectangle + rhombus + dart)
    quads = np.array([[0, 1, 2, 3], [4, 5, 6, 7], [3, 2, 1, 0], [8, 9, 10, 11]])
    sj = corner_scaled_jacobians(nodes, quads)
    assert np.allclose(sj[0], 1.0, atol=1e-14)
    assert np.allclose(sj[1], np.sin(np.pi / 3.0), atol=1e-14)
    assert np.allclose(sj[2], -1.0, atol=1e-14)
    assert sj[3, 3] < 0.0 and np.all(sj[3, :3] > 0.0)
    assert edge_aspect_ratios(nodes, quads)[0] == pytest.approx(2.0, abs=1e-14)
    assert element_measures(QUAD4, nodes, quads)[:3] == pytest.approx(
        [2.0, np.sin(np.pi / 3), -2.0]
    )


def test_orientation_fix_and_boundary_loop():
    """Clockwise quads are flipped; a 2x1 strip's boundary is its 6 nodes counter-clockwise."""
    nodes = np.array([[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]], dtype=float)
    quads = np.array([[0, 3, 4, 1], [1, 2, 5, 4]])  # first one clockwise
    oriented = orient_counter_clockwise(nodes, quads)
    assert np.all(element_measures(QUAD4, nodes, oriented) > 0.0)
    assert np.array_equal(oriented[1], quads[1])
    assert np.array_equal(boundary_loop(oriented), [0, 1, 2, 5, 4, 3])


def test_boundary_loop_refuses_two_pieces():
    """Two separate squares have two boundary loops: MeshTopologyError, not a wrong answer."""
    quads = np.array([[0, 1, 2, 3], [4, 5, 6, 7]])
    with pytest.raises(MeshTopologyError, match="one closed loop"):
        boundary_loop(quads)
