"""Slow NumPy twins of the analysis kernels, and synthetic snapshots with known answers.

The twins use other methods than the kernels: the clipped area integrates the length of
vertical slices (exact for polygons: piecewise linear between breakpoints) instead of clipping
polygons; the raster tests every pixel centre against every quad by the crossing number.
"""

import itertools

import numpy as np

import packings
from mpfem.analysis import Snapshot
from mpfem.mesh import mesh_packing
from packings.model import Packing


def lattice_snapshot(rows=4, columns=4, diameter=2.0, fineness=8, materials=None, **fields):
    """Undeformed tetragonal lattice meshed; die = the lattice's box; optional cell fields."""
    packing = packings.tetragonal(rows=rows, columns=columns, diameter=diameter)
    if materials is not None:
        packing = Packing(packing.die, packing.centres, packing.radii, np.asarray(materials))
    mesh = mesh_packing(packing, fineness=fineness)
    snapshot = Snapshot(
        time_s=0.0,
        nodes=mesh.nodes,
        quads=mesh.elements,
        element_body=mesh.element_body,
        element_material=mesh.element_material,
        cell_data=dict(fields),
        die_width=packing.die.width,
        cavity_height=packing.die.height,
        body_material=tuple(packing.material),
    )
    return snapshot, mesh, packing


def grid_body(nx, ny, h, removed=()):
    """One body: an nx x ny grid of square quads of side h from (0, 0), some cells removed."""
    ix, iy = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="xy")
    nodes = np.column_stack([ix.ravel() * h, iy.ravel() * h]).astype(float)

    def node(i, j):
        return j * (nx + 1) + i

    quads = [
        [node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1)]
        for j in range(ny)
        for i in range(nx)
        if (i, j) not in set(removed)
    ]
    return nodes, np.array(quads)


def clipped_area_twin(polygon, box):
    """Area of a simple polygon (k, 2) inside box (x0, x1, y0, y1) by slice integration."""
    x0, x1, y0, y1 = box
    a, b = polygon, np.roll(polygon, -1, axis=0)
    breaks = [*polygon[:, 0], x0, x1]
    for y in (y0, y1):  # where edges cross the box's horizontal sides
        dy = b[:, 1] - a[:, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (y - a[:, 1]) / dy
        ok = (dy != 0) & (t >= 0) & (t <= 1)
        breaks += list(a[ok, 0] + t[ok] * (b[ok, 0] - a[ok, 0]))
    breaks = np.unique(np.clip(breaks, x0, x1))

    def slice_length(x):
        dx = b[:, 0] - a[:, 0]
        cross = ((a[:, 0] <= x) & (b[:, 0] > x)) | ((b[:, 0] <= x) & (a[:, 0] > x))
        ys = np.sort(a[cross, 1] + (x - a[cross, 0]) / dx[cross] * (b[cross, 1] - a[cross, 1]))
        pairs = ys.reshape(-1, 2)
        return np.sum(np.clip(np.minimum(pairs[:, 1], y1) - np.maximum(pairs[:, 0], y0), 0, None))

    total = 0.0
    for lo, hi in itertools.pairwise(breaks):
        # slice length is linear inside (lo, hi): the midpoint rule is exact
        total += (hi - lo) * slice_length(0.5 * (lo + hi))
    return total


def raster_twin(nodes, quads, pixel, nx, ny):
    """Pixel-centre raster by the crossing number of each centre against each quad."""
    cx, cy = np.meshgrid((np.arange(nx) + 0.5) * pixel, (np.arange(ny) + 0.5) * pixel)
    p = np.column_stack([cx.ravel(), cy.ravel()])
    inside = np.zeros(len(p), dtype=bool)
    for quad in quads:
        v = nodes[quad]
        w = np.roll(v, -1, axis=0)
        straddle = (v[None, :, 1] > p[:, None, 1]) != (w[None, :, 1] > p[:, None, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = v[None, :, 0] + (p[:, None, 1] - v[None, :, 1]) * (w[:, 0] - v[:, 0]) / (
                w[:, 1] - v[:, 1]
            )
        inside |= (np.sum(straddle & (xc > p[:, None, 0]), axis=1) % 2) == 1
    return inside.reshape(ny, nx)
