"""Relative density: the pressure at a density along a run's curve; local density of a compact.

:func:`pressure_at_density` reads a loading curve (history rows as arrays) at given relative
densities, the one implementation that ``mpfem run``'s table, the sweeps' summary.csv and the
studies use. The rest measures the local relative density of a deformed compact: horizontal
layers, near vs far from the die wall.

The solid area in a rectangle of the die is the exact area of the quads clipped to it
(Sutherland-Hodgman clipping of each quad, then the shoelace formula), so a density is exact for
the meshed geometry; overlaps between bodies in penalty contact are counted twice, which is of
the order of the contact penetration.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np

from mpfem.analysis.snapshots import AnalysisError, Snapshot

LAYER_NAMES_3 = ("bottom", "middle", "top")


def pressure_at_density(
    rho: np.ndarray,
    pressure: np.ndarray,
    levels: Iterable[float],
    *,
    tolerance: float = 0.0,
    started_above: Literal["none", "first"] = "none",
) -> list[float | None]:
    """Punch pressure (MPa) where a loading curve first reaches each relative density level.

    The first row ``i`` with ``rho[i] >= level - tolerance`` is the first crossing; the value
    there is linear between rows ``i - 1`` and ``i``:
    ``p = p[i-1] + w (p[i] - p[i-1])``, ``w = min((level - rho[i-1]) / (rho[i] - rho[i-1]), 1)``
    (the min only acts within ``tolerance`` below the level; without a tolerance w <= 1 anyway).
    ``pressure`` may be any quantity recorded along the curve (true strain, energies, MPa or
    their own units): the same rows and weight give its value at the same density.

    Parameters
    ----------
    rho : (n,) relative density of the rows, dimensionless (the caller picks the rows, e.g.
        the loading stage).
    pressure : (n,) the quantity to read at the levels, e.g. punch pressure in MPa.
    levels : relative densities, dimensionless.
    tolerance : a row this close below a level counts as reaching it (a run stopped at its
        target density reaches it to rounding), dimensionless; 0: exact.
    started_above : a curve whose first row is already past a level (by more than
        ``tolerance``): ``"none"`` gives None there (the pressure that reached it is not on
        the curve), ``"first"`` gives the first row's value. A first row within
        ``tolerance`` of the level gives the first row's value in both cases.

    Returns
    -------
    list of float or None
        One value per level; None where the curve never reaches the level (and see
        ``started_above``).
    """
    rho = np.asarray(rho, dtype=float)
    pressure = np.asarray(pressure, dtype=float)
    if rho.ndim != 1 or pressure.shape != rho.shape:
        raise ValueError(
            f"rho and pressure must be two 1D arrays of one length, got {rho.shape} and "
            f"{pressure.shape}"
        )
    if started_above not in ("none", "first"):
        raise ValueError(f"started_above must be 'none' or 'first', got {started_above!r}")
    if not (np.isfinite(tolerance) and tolerance >= 0.0):
        raise ValueError(f"tolerance must be finite and >= 0, got {tolerance}")
    out: list[float | None] = []
    for level in levels:
        reached = np.flatnonzero(rho >= level - tolerance)
        if reached.size == 0:
            out.append(None)
            continue
        i = int(reached[0])
        if i == 0:
            within = abs(rho[0] - level) <= tolerance
            out.append(float(pressure[0]) if within or started_above == "first" else None)
            continue
        weight = min((level - rho[i - 1]) / (rho[i] - rho[i - 1]), 1.0)
        out.append(float(pressure[i - 1] + weight * (pressure[i] - pressure[i - 1])))
    return out


@dataclass(frozen=True)
class LayerDensities:
    """Relative density of horizontal bands of the die, bottom to top.

    Attributes
    ----------
    bounds : ndarray, shape (n_layers + 1,)
        Band limits in height above the bottom punch, mm.
    density : ndarray, shape (n_layers,)
        Solid area of each band over its area (die width x band height), dimensionless.
    names : tuple of str
        ``("bottom", "middle", "top")`` for three layers, else ``("layer 1", ...)``.
    """

    bounds: np.ndarray
    density: np.ndarray
    names: tuple[str, ...]


@dataclass(frozen=True)
class WallZoneDensities:
    """Relative density next to the die walls and away from them.

    Attributes
    ----------
    zone_width : float
        Width of the zone along each side wall, mm.
    near_wall : float
        Density of the two strips [0, w] and [width - w, width] (full cavity height).
    far_from_wall : float
        Density of the strip [w, width - w].
    """

    zone_width: float
    near_wall: float
    far_from_wall: float


def solid_area_in_box(snapshot: Snapshot, box: tuple[float, float, float, float]) -> float:
    """Area of the meshed solid inside the rectangle ``box`` = (x0, x1, y0, y1), mm^2."""
    x0, x1, y0, y1 = (float(v) for v in box)
    if not (np.isfinite([x0, x1, y0, y1]).all() and x1 >= x0 and y1 >= y0):
        raise AnalysisError(f"box must be finite (x0, x1, y0, y1) with x0 <= x1, y0 <= y1: {box}")
    out = np.zeros(snapshot.n_elements)
    clipped_quad_areas(snapshot.nodes, snapshot.quads, np.array([x0, x1, y0, y1]), out)
    return float(out.sum())


def layer_densities(snapshot: Snapshot, n_layers: int = 3) -> LayerDensities:
    """Relative density of ``n_layers`` equal horizontal bands of the current cavity."""
    if n_layers < 1:
        raise AnalysisError(f"n_layers must be >= 1, got {n_layers}")
    width, height = snapshot.die()
    bounds = np.linspace(0.0, height, n_layers + 1)
    band = height / n_layers
    density = np.array(
        [
            solid_area_in_box(snapshot, (0.0, width, bounds[k], bounds[k + 1])) / (width * band)
            for k in range(n_layers)
        ]
    )
    names = LAYER_NAMES_3 if n_layers == 3 else tuple(f"layer {k + 1}" for k in range(n_layers))
    return LayerDensities(bounds, density, names)


def wall_zone_densities(snapshot: Snapshot, zone_width: float | None = None) -> WallZoneDensities:
    """Density of the strips along the side walls against that of the rest of the cavity.

    Parameters
    ----------
    zone_width : float, optional
        Strip width, mm; default the mean particle diameter (from the current areas).
    """
    width, height = snapshot.die()
    if zone_width is None:
        zone_width = float(np.mean(2.0 * np.sqrt(snapshot.body_areas / np.pi)))
    if not 0.0 < zone_width < 0.5 * width:
        raise AnalysisError(f"zone_width must lie in (0, {0.5 * width}) mm, got {zone_width}")
    left = solid_area_in_box(snapshot, (0.0, zone_width, 0.0, height))
    right = solid_area_in_box(snapshot, (width - zone_width, width, 0.0, height))
    middle = solid_area_in_box(snapshot, (zone_width, width - zone_width, 0.0, height))
    return WallZoneDensities(
        zone_width=zone_width,
        near_wall=(left + right) / (2.0 * zone_width * height),
        far_from_wall=middle / ((width - 2.0 * zone_width) * height),
    )


def clipped_quad_areas(
    nodes: np.ndarray, quads: np.ndarray, box: np.ndarray, out: np.ndarray
) -> None:
    """Fill ``out`` (n_elements,) with the signed area of each quad inside ``box``, mm^2.

    Parameters
    ----------
    nodes : ndarray, shape (n_nodes, 2)
    quads : ndarray of int, shape (n_elements, 4)
    box : ndarray, shape (4,)
        (x0, x1, y0, y1), mm.
    out : ndarray, shape (n_elements,)
    """
    nodes = np.ascontiguousarray(nodes, dtype=np.float64)
    quads = np.ascontiguousarray(quads, dtype=np.int64)
    if out.shape != (len(quads),) or box.shape != (4,):
        raise AnalysisError("clipped_quad_areas: out must be (n_elements,), box (4,)")
    _clipped_quad_areas(nodes, quads, np.asarray(box, dtype=np.float64), out)


@numba.njit(cache=True)
def _clipped_quad_areas(nodes, quads, box, out):
    """Sutherland-Hodgman clipping of every quad to the box, then the shoelace area."""
    polygon = np.empty((12, 2))
    clipped = np.empty((12, 2))
    for e in range(quads.shape[0]):
        n = 4
        for k in range(4):
            polygon[k, 0] = nodes[quads[e, k], 0]
            polygon[k, 1] = nodes[quads[e, k], 1]
        for side in range(4):
            axis = side // 2
            sign = 1.0 if side % 2 == 0 else -1.0  # keep x >= x0, x <= x1, y >= y0, y <= y1
            bound = box[side]
            m = 0
            for k in range(n):
                q = (k + 1) % n
                dp = sign * (polygon[k, axis] - bound)
                dq = sign * (polygon[q, axis] - bound)
                if dp >= 0.0:
                    clipped[m, 0] = polygon[k, 0]
                    clipped[m, 1] = polygon[k, 1]
                    m += 1
                if (dp >= 0.0) != (dq >= 0.0):
                    t = dp / (dp - dq)
                    clipped[m, 0] = polygon[k, 0] + t * (polygon[q, 0] - polygon[k, 0])
                    clipped[m, 1] = polygon[k, 1] + t * (polygon[q, 1] - polygon[k, 1])
                    m += 1
            for k in range(m):
                polygon[k, 0] = clipped[k, 0]
                polygon[k, 1] = clipped[k, 1]
            n = m
            if n == 0:
                break
        area = 0.0
        for k in range(n):
            q = (k + 1) % n
            area += polygon[k, 0] * polygon[q, 1] - polygon[q, 0] * polygon[k, 1]
        out[e] = 0.5 * area
