"""A structured mesh of one rectangular brick of Hex8 elements (a single body, 3D).

The brick [0, lx] x [0, ly] x [0, lz] (mm) is cut into nx x ny x nz equal hexahedra. Node
``i + (nx + 1) (j + (ny + 1) k)`` sits at (i lx / nx, j ly / ny, k lz / nz); every element lists
its nodes in the VTK hexahedron order of :data:`mpfem.element.types.HEX8` (bottom face z-
counter-clockwise seen from +z, then the top face), so its volume is positive. The boundary
facets are the element faces on the brick's surface, each ordered counter-clockwise seen from
outside (the descriptor's ``facets``), as 3D contact surfaces take them.
"""

from __future__ import annotations

import math

import numpy as np

from mpfem.element.types import HEX8
from mpfem.mesh.disc import MeshParameterError
from mpfem.mesh.multibody import MultiBodyMesh


def brick_mesh(
    size: tuple[float, float, float],
    divisions: tuple[int, int, int],
    material: str = "brick",
) -> MultiBodyMesh:
    """The structured Hex8 mesh of a brick as a one-body MultiBodyMesh.

    Parameters
    ----------
    size : (lx, ly, lz) edge lengths, mm, each > 0 and finite.
    divisions : (nx, ny, nz) elements along each edge, integers >= 1.
    material : label of the brick's one material.

    Returns
    -------
    MultiBodyMesh with (nx+1)(ny+1)(nz+1) nodes (n, 3), nx ny nz elements (m, 8), the
    boundary faces (k, 4) as ``boundary_segments``; ``body_centres`` the brick's centre and
    ``body_radii`` the radius of its circumscribed sphere (half the space diagonal), mm.
    """
    if len(size) != 3 or not all(isinstance(v, (int, float)) for v in size):
        raise MeshParameterError(
            f"size must be three edge lengths (lx, ly, lz) in mm, got {size!r}"
        )
    lengths = np.array(size, dtype=float)
    if not (np.all(np.isfinite(lengths)) and np.all(lengths > 0.0)):
        raise MeshParameterError(f"brick edge lengths must be positive and finite, got {size!r}")
    if len(divisions) != 3 or not all(
        isinstance(d, (int, np.integer)) and not isinstance(d, bool) and d >= 1 for d in divisions
    ):
        raise MeshParameterError(
            f"divisions must be three integers >= 1 (nx, ny, nz), got {divisions!r}"
        )
    nx, ny, nz = (int(d) for d in divisions)
    axes = [
        np.linspace(0.0, length, count + 1)
        for length, count in zip(lengths, (nx, ny, nz), strict=True)
    ]
    z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    nodes = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)

    def node(i, j, k):
        return i + (nx + 1) * (j + (ny + 1) * k)

    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    i, j, k = i.ravel(), j.ravel(), k.ravel()
    # the reference corners (-1/+1 per axis) of HEX8 mapped to index offsets 0/1
    offsets = ((HEX8.reference_nodes + 1.0) / 2.0).astype(np.int64)
    elements = np.stack([node(i + a, j + b, k + c) for a, b, c in offsets], axis=1)
    faces = _boundary_faces(elements, (nx, ny, nz))
    m, n = len(elements), len(nodes)
    return MultiBodyMesh(
        nodes=nodes,
        elements=elements,
        element_body=np.zeros(m, dtype=np.int64),
        element_material=np.zeros(m, dtype=np.int64),
        materials=(material,),
        node_body=np.zeros(n, dtype=np.int64),
        boundary_segments=faces,
        segment_body=np.zeros(len(faces), dtype=np.int64),
        body_node_start=np.array([0, n]),
        body_element_start=np.array([0, m]),
        body_segment_start=np.array([0, len(faces)]),
        body_centres=(0.5 * lengths)[None, :],
        body_radii=np.array([0.5 * math.sqrt(float(lengths @ lengths))]),
        body_material=np.zeros(1, dtype=np.int64),
    )


def _boundary_faces(elements: np.ndarray, divisions: tuple[int, int, int]) -> np.ndarray:
    """The faces (k, 4) of the brick's elements that lie on its surface, outward order.

    HEX8.facets are z-, z+, y-, x+, y+, x-; a face is on the surface when its element is in
    the first or last layer along that axis.
    """
    nx, ny, nz = divisions
    index = np.arange(len(elements))
    i, j, k = index % nx, (index // nx) % ny, index // (nx * ny)
    on_surface = (k == 0, k == nz - 1, j == 0, i == nx - 1, j == ny - 1, i == 0)
    blocks = [
        elements[np.flatnonzero(where)][:, facet]
        for facet, where in zip(HEX8.facets, on_surface, strict=True)
    ]
    return np.concatenate(blocks, axis=0)
