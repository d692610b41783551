"""Voids of a deformed compact: solid vs empty rasterised inside the die, empty regions labelled.

Pixels tile the cavity [0, width] x [0, height] exactly: nx = round(width / pixel_size) columns
and ny = round(height / pixel_size) rows, so a pixel is width / nx by height / ny, nearly square
of side ``pixel_size``; a pixel is solid when its centre lies in a quad. Voids are found on a sealed
raster, where a pixel is solid when it meets a quad at all: there, empty space that narrows below
one pixel (a point contact between two discs, a gap thinner than a pixel) is closed, so the voids
on either side stay apart. The sealed voids are labelled by 4-connectivity
(scipy.ndimage.label); every empty pixel of the centre raster then joins the nearest sealed void.
The area of a void is its pixel count times the pixel area: its error is of the order of the
void's perimeter times the pixel size. Voids thinner than about one pixel everywhere, or smaller
than ``min_area``, are not resolved: their pixels join the nearest void (they still count in the
porosity).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy import ndimage

from mpfem.analysis.snapshots import AnalysisError, Snapshot

# Default pixel size as a fraction of the median boundary segment length: fine enough that a
# void bounded by a few segments spans several pixels.
PIXEL_FRACTION = 0.2
MAX_PIXELS = 50_000_000
# Smallest void, as a fraction of the squared median boundary segment length s: between two
# polygonised discs in point contact the facets leave pockets up to 0.5 s^2 along the cusps of
# the void (HCP lattice, fineness 20), which are not voids of their own; the smallest real
# voids of the lattices are 1.5 s^2 (corner voids of the square lattice, fineness 8) and larger.
MIN_VOID_FRACTION = 0.75


@dataclass(frozen=True, eq=False)
class Voids:
    """The empty regions of the cavity.

    Attributes
    ----------
    pixel_size : tuple of float
        Pixel width and height, mm.
    solid : ndarray of bool, shape (ny, nx)
        Solid pixels; row 0 is the bottom of the die.
    labels : ndarray of int, shape (ny, nx)
        Void number (1 .. count) of each empty pixel, 0 on solid.
    areas : ndarray, shape (count,)
        Void areas, mm^2, in label order.
    centroids : ndarray, shape (count, 2)
        Void centroids, mm.
    porosity : float
        Empty area over cavity area, dimensionless.
    """

    pixel_size: tuple[float, float]
    solid: np.ndarray
    labels: np.ndarray
    areas: np.ndarray
    centroids: np.ndarray
    porosity: float

    @property
    def count(self) -> int:
        """Number of voids."""
        return len(self.areas)

    @property
    def largest_area(self) -> float:
        """Area of the largest void, mm^2 (0 without voids)."""
        return float(self.areas.max()) if self.count else 0.0

    def equivalent_diameters(self) -> np.ndarray:
        """Diameter of the disc of each void's area, mm, shape (count,)."""
        return 2.0 * np.sqrt(self.areas / np.pi)


def default_pixel_size(snapshot: Snapshot) -> float:
    """``PIXEL_FRACTION`` times the median boundary segment length, mm."""
    return PIXEL_FRACTION * _median_segment_length(snapshot)


def _median_segment_length(snapshot: Snapshot) -> float:
    segments = snapshot.boundary.segments
    lengths = np.linalg.norm(np.diff(snapshot.nodes[segments], axis=1)[:, 0], axis=1)
    return float(np.median(lengths))


def solid_mask(snapshot: Snapshot, pixel_size: float, overlap: bool = False) -> np.ndarray:
    """Solid pixels of the cavity, bool (ny, nx), row 0 at the bottom.

    Parameters
    ----------
    snapshot : Snapshot
        With the die known.
    pixel_size : float
        Nominal pixel side, mm (see the module docstring).
    overlap : bool
        False: a pixel is solid when its centre is in a quad; True: when it meets a quad.
    """
    width, height = snapshot.die()
    if not (np.isfinite(pixel_size) and pixel_size > 0.0):
        raise AnalysisError(f"pixel_size must be positive and finite, got {pixel_size}")
    nx, ny = max(round(width / pixel_size), 1), max(round(height / pixel_size), 1)
    if nx * ny > MAX_PIXELS:
        raise AnalysisError(
            f"pixel_size {pixel_size} mm gives {nx} x {ny} pixels (more than {MAX_PIXELS})"
        )
    mask = np.zeros((ny, nx), dtype=np.bool_)
    _rasterise_quads(
        np.ascontiguousarray(snapshot.nodes, dtype=np.float64),
        np.ascontiguousarray(snapshot.quads, dtype=np.int64),
        width / nx,
        height / ny,
        bool(overlap),
        mask,
    )
    return mask


def find_voids(
    snapshot: Snapshot, pixel_size: float | None = None, min_area: float | None = None
) -> Voids:
    """Rasterise the cavity and label its empty regions.

    Parameters
    ----------
    snapshot : Snapshot
        With ``die_width`` and ``cavity_height`` known.
    pixel_size : float, optional
        Pixel side, mm; default :func:`default_pixel_size`.
    min_area : float, optional
        Sealed voids smaller than this (mm^2) are not voids of their own: their pixels join
        the nearest void. Default ``MIN_VOID_FRACTION`` times the squared median boundary
        segment length.
    """
    h = default_pixel_size(snapshot) if pixel_size is None else float(pixel_size)
    if min_area is None:
        min_area = MIN_VOID_FRACTION * _median_segment_length(snapshot) ** 2
    width, height = snapshot.die()
    solid = solid_mask(snapshot, h)
    sealed = solid_mask(snapshot, h, overlap=True)
    ny, nx = solid.shape
    hx, hy = width / nx, height / ny
    pixel_area = hx * hy
    labels, count = _void_labels(solid, sealed, min_area / pixel_area)
    pixels = np.bincount(labels.ravel(), minlength=count + 1)[1:]
    y, x = np.mgrid[0:ny, 0:nx]
    centroids = np.zeros((count, 2))
    for k, (coordinate, size) in enumerate(((x, hx), (y, hy))):
        sums = np.bincount(labels.ravel(), ((coordinate + 0.5) * size).ravel(), count + 1)[1:]
        centroids[:, k] = sums / np.maximum(pixels, 1)
    return Voids(
        pixel_size=(hx, hy),
        solid=solid,
        labels=labels,
        areas=pixels * pixel_area,
        centroids=centroids,
        porosity=float(np.count_nonzero(~solid) / solid.size),
    )


def _void_labels(
    solid: np.ndarray, sealed: np.ndarray, min_pixels: float
) -> tuple[np.ndarray, int]:
    """Labels of the voids of the sealed raster, extended to every empty pixel of ``solid``.

    Each empty pixel joins the nearest sealed void (Euclidean distance transform), so the thin
    cusps of a void next to a point contact belong to it. Voids that end up with fewer than
    ``min_pixels`` pixels are dropped from the sealed raster and their pixels re-assigned.
    """
    seeds, count = ndimage.label(~sealed)
    labels = _grow(seeds, solid, count)
    sizes = np.bincount(labels.ravel(), minlength=count + 1)
    keep = sizes >= min_pixels
    keep[0] = False
    if keep[1:].all():
        return labels, count
    renumber = np.zeros(count + 1, dtype=seeds.dtype)
    renumber[keep] = np.arange(1, keep.sum() + 1)
    count = int(keep.sum())
    return _grow(renumber[seeds], solid, count), count


def _grow(seeds: np.ndarray, solid: np.ndarray, count: int) -> np.ndarray:
    """Every empty pixel of ``solid`` takes the label of its nearest seed pixel."""
    if not count:
        return np.zeros_like(seeds)
    _, (row, col) = ndimage.distance_transform_edt(seeds == 0, return_indices=True)
    return np.where(solid, 0, seeds[row, col])


@numba.njit(cache=True)
def _rasterise_quads(nodes, quads, hx, hy, overlap, mask):
    """Set mask[j, i] where pixel (i, j) is solid.

    Pixel (i, j) spans [i hx, (i + 1) hx] x [j hy, (j + 1) hy]. With ``overlap`` False it is solid
    when its centre lies in a quad's triangle; with ``overlap`` True when the square meets the
    triangle (separating axes: the triangle's edge normals; the grid axes come from the loops).
    """
    ny, nx = mask.shape
    corners = np.array([[0, 1, 2], [0, 2, 3]])
    px = np.empty(3)
    py = np.empty(3)
    half_x = 0.5 * hx if overlap else 0.0
    half_y = 0.5 * hy if overlap else 0.0
    for e in range(quads.shape[0]):
        for t in range(2):
            for k in range(3):
                px[k] = nodes[quads[e, corners[t, k]], 0]
                py[k] = nodes[quads[e, corners[t, k]], 1]
            area = (px[1] - px[0]) * (py[2] - py[0]) - (py[1] - py[0]) * (px[2] - px[0])
            if area == 0.0:
                continue
            orientation = 1.0 if area > 0.0 else -1.0
            lo_x, hi_x = min(px[0], px[1], px[2]) - half_x, max(px[0], px[1], px[2]) + half_x
            lo_y, hi_y = min(py[0], py[1], py[2]) - half_y, max(py[0], py[1], py[2]) + half_y
            i0 = max(int(np.ceil(lo_x / hx - 0.5)), 0)
            i1 = min(int(np.floor(hi_x / hx - 0.5)), nx - 1)
            j0 = max(int(np.ceil(lo_y / hy - 0.5)), 0)
            j1 = min(int(np.floor(hi_y / hy - 0.5)), ny - 1)
            for j in range(j0, j1 + 1):
                cy = (j + 0.5) * hy
                for i in range(i0, i1 + 1):
                    cx = (i + 0.5) * hx
                    inside = True
                    for k in range(3):
                        ax, ay = px[k], py[k]
                        ex, ey = px[(k + 1) % 3] - ax, py[(k + 1) % 3] - ay
                        length = np.sqrt(ex * ex + ey * ey)
                        # signed distance of the centre to the edge line, positive inside
                        distance = orientation * (ex * (cy - ay) - ey * (cx - ax)) / length
                        reach = (half_x * abs(ey) + half_y * abs(ex)) / length
                        if distance < -reach:
                            inside = False
                            break
                    if inside:
                        mask[j, i] = True
