"""Per-particle field statistics, soft vs hard comparisons, and stress profiles inside a particle.

Element fields are constant per quad (one value per element in the snapshots), so a particle's
mean is the area-weighted mean of its elements, and its maximum / minimum are element values.
A profile along a line samples points located in the deformed quads: nodal fields are
interpolated bilinearly (inverse isoparametric map), element fields are read off the element.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpfem.analysis.snapshots import AnalysisError, Snapshot

# Barycentric slack when locating points: a sample on a shared edge or the particle surface
# must still be found despite round-off in the deformed coordinates.
LOCATE_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class ParticleStatistics:
    """One element field summarised per particle.

    Attributes
    ----------
    field : str
        Field name (e.g. ``von_mises`` MPa, ``equivalent_plastic_strain`` -).
    mean, maximum, minimum : ndarray, shape (n_bodies,)
        Area-weighted mean, largest and smallest element value of each particle, field units.
    area : ndarray, shape (n_bodies,)
        Current particle area, mm^2.
    centroid : ndarray, shape (n_bodies, 2)
        Current area centroid, mm.
    material : tuple of str
        Material label of each particle.
    """

    field: str
    mean: np.ndarray
    maximum: np.ndarray
    minimum: np.ndarray
    area: np.ndarray
    centroid: np.ndarray
    material: tuple[str, ...]


@dataclass(frozen=True)
class MaterialStatistics:
    """A field over the particles of one material.

    Attributes
    ----------
    material : str
        Material label.
    particles : int
        Number of particles.
    mean : float
        Area-weighted mean over all their elements, field units.
    particle_mean_low, particle_mean_high : float
        Smallest and largest particle mean.
    maximum, minimum : float
        Largest and smallest element value.
    """

    material: str
    particles: int
    mean: float
    particle_mean_low: float
    particle_mean_high: float
    maximum: float
    minimum: float


@dataclass(frozen=True, eq=False)
class LineProfile:
    """A field sampled along a line from a particle's centre to its surface.

    Attributes
    ----------
    body : int
        The particle.
    field : str
        Field sampled.
    distance : ndarray, shape (n_points,)
        Distance from the start point, mm.
    points : ndarray, shape (n_points, 2)
        Sample positions, mm.
    values : ndarray, shape (n_points,)
        Field values, field units.
    surface_distance : float
        Distance from the start to the particle surface along the line, mm.
    """

    body: int
    field: str
    distance: np.ndarray
    points: np.ndarray
    values: np.ndarray
    surface_distance: float


def particle_statistics(snapshot: Snapshot, field: str = "von_mises") -> ParticleStatistics:
    """Area-weighted mean, max and min of element field ``field`` for every particle."""
    values = snapshot.cell_field(field)
    n = snapshot.n_bodies
    body = snapshot.element_body
    area = np.abs(snapshot.element_areas)
    total = np.bincount(body, area, minlength=n)
    if np.any(total <= 0.0):
        raise AnalysisError("a body id has no elements (body ids must run 0 .. n - 1)")
    maximum = np.full(n, -np.inf)
    minimum = np.full(n, np.inf)
    np.maximum.at(maximum, body, values)
    np.minimum.at(minimum, body, values)
    return ParticleStatistics(
        field=field,
        mean=np.bincount(body, area * values, minlength=n) / total,
        maximum=maximum,
        minimum=minimum,
        area=total,
        centroid=snapshot.body_centroids,
        material=snapshot.materials_of_bodies(),
    )


def material_statistics(
    snapshot: Snapshot, field: str = "von_mises"
) -> dict[str, MaterialStatistics]:
    """Statistics of ``field`` for the particles of each material (e.g. soft vs hard)."""
    per_particle = particle_statistics(snapshot, field)
    labels = np.array(per_particle.material)
    out = {}
    for label in sorted(set(per_particle.material)):
        mine = labels == label
        area = per_particle.area[mine]
        out[label] = MaterialStatistics(
            material=label,
            particles=int(mine.sum()),
            mean=float(np.sum(area * per_particle.mean[mine]) / area.sum()),
            particle_mean_low=float(per_particle.mean[mine].min()),
            particle_mean_high=float(per_particle.mean[mine].max()),
            maximum=float(per_particle.maximum[mine].max()),
            minimum=float(per_particle.minimum[mine].min()),
        )
    return out


def locate_points(
    snapshot: Snapshot, points: np.ndarray, elements: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The quad holding each point and the point's local coordinates in it.

    Parameters
    ----------
    snapshot : Snapshot
    points : ndarray, shape (n_points, 2)
        Positions, mm.
    elements : ndarray of int, optional
        Quads to search (default: all).

    Returns
    -------
    element : ndarray of int, shape (n_points,)
        Quad index, -1 for points in no quad.
    local : ndarray, shape (n_points, 2)
        (xi, eta) in [-1, 1]^2 of the bilinear map of that quad (NaN where not found).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    candidates = np.arange(snapshot.n_elements) if elements is None else np.asarray(elements)
    x = snapshot.nodes[snapshot.quads[candidates]]  # (m, 4, 2)
    found = np.full(len(points), -1, dtype=np.int64)
    for a, b, c in ((0, 1, 2), (0, 2, 3)):
        inside = _in_triangles(points, x[:, a], x[:, b], x[:, c])  # (n_points, m)
        hit = inside.any(axis=1) & (found < 0)
        found[hit] = candidates[np.argmax(inside[hit], axis=1)]
    local = np.full((len(points), 2), np.nan)
    ok = found >= 0
    local[ok] = _inverse_bilinear(snapshot.nodes[snapshot.quads[found[ok]]], points[ok])
    return found, local


def sample_field(snapshot: Snapshot, field: str, points: np.ndarray) -> np.ndarray:
    """``field`` at ``points`` (n, 2) mm: nodal fields bilinear, element fields per element.

    NaN for points outside every quad.
    """
    element, local = locate_points(snapshot, points)
    out = np.full(len(element), np.nan)
    ok = element >= 0
    out[ok] = sample_field_at(snapshot, field, element[ok], local[ok])
    return out


def line_profile(
    snapshot: Snapshot,
    body: int,
    direction: tuple[float, float] | np.ndarray,
    field: str = "von_mises",
    n_points: int = 51,
    start: tuple[float, float] | np.ndarray | None = None,
) -> LineProfile:
    """``field`` along a straight line from inside particle ``body`` to its surface.

    Parameters
    ----------
    snapshot : Snapshot
    body : int
        Particle index.
    direction : (2,) array-like
        Direction of the line (any length > 0).
    field : str
        Element or nodal scalar field.
    n_points : int
        Samples from the start to the surface, both included (>= 2).
    start : (2,) array-like, optional
        Start point, mm, inside the particle; default its current area centroid.
    """
    if not 0 <= body < snapshot.n_bodies:
        raise AnalysisError(f"body {body} does not exist (0 .. {snapshot.n_bodies - 1})")
    if n_points < 2:
        raise AnalysisError(f"n_points must be >= 2, got {n_points}")
    d = np.asarray(direction, dtype=float)
    if d.shape != (2,) or not np.linalg.norm(d) > 0.0:
        raise AnalysisError(f"direction must be a non-zero 2-vector, got {direction!r}")
    d = d / np.linalg.norm(d)
    origin = snapshot.body_centroids[body] if start is None else np.asarray(start, dtype=float)
    segments = snapshot.boundary.of_body(body)
    reach = _ray_exit(snapshot.nodes, segments, origin, d)
    if reach is None:
        raise AnalysisError(f"the line from {origin} along {d} does not leave body {body}")
    distance = np.linspace(0.0, reach, n_points)
    points = origin + distance[:, None] * d
    own = np.flatnonzero(snapshot.element_body == body)
    element, local = locate_points(snapshot, points, own)
    if np.any(element < 0):
        raise AnalysisError(f"the start point {origin} is not inside body {body}")
    values = sample_field_at(snapshot, field, element, local)
    return LineProfile(body, field, distance, points, values, float(reach))


def sample_field_at(
    snapshot: Snapshot, field: str, element: np.ndarray, local: np.ndarray
) -> np.ndarray:
    """``field`` at points already located (``element``, ``local`` from :func:`locate_points`)."""
    if field in snapshot.point_data:
        nodal = np.asarray(snapshot.point_data[field], dtype=float)
        if nodal.ndim != 1:
            raise AnalysisError(f"point field {field!r} is not a scalar field")
        shape = _shape_functions(local[:, 0], local[:, 1])
        return np.sum(shape * nodal[snapshot.quads[element]], axis=1)
    return snapshot.cell_field(field)[element]


def _in_triangles(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(n_points, m) whether each point lies in each triangle (a, b, c), edges included."""
    p = p[:, None, :]

    def cross(u, v, w):
        return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (
            w[..., 0] - u[..., 0]
        )

    area = cross(a, b, c)[None]
    scale = np.where(area != 0.0, area, np.inf)
    l1, l2, l3 = cross(p, b, c) / scale, cross(a, p, c) / scale, cross(a, b, p) / scale
    return (l1 >= -LOCATE_TOLERANCE) & (l2 >= -LOCATE_TOLERANCE) & (l3 >= -LOCATE_TOLERANCE)


def _shape_functions(xi: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """Bilinear shape functions of the 4-node quad, shape (n, 4)."""
    return 0.25 * np.column_stack(
        [(1 - xi) * (1 - eta), (1 + xi) * (1 - eta), (1 + xi) * (1 + eta), (1 - xi) * (1 + eta)]
    )


def _inverse_bilinear(x: np.ndarray, points: np.ndarray, iterations: int = 30) -> np.ndarray:
    """(xi, eta) with sum N_i(xi, eta) x_i = point, by Newton, for quads x (n, 4, 2)."""
    local = np.zeros((len(points), 2))
    for _ in range(iterations):
        xi, eta = local[:, 0], local[:, 1]
        residual = np.einsum("na,nak->nk", _shape_functions(xi, eta), x) - points
        d_xi = 0.25 * np.column_stack([-(1 - eta), 1 - eta, 1 + eta, -(1 + eta)])
        d_eta = 0.25 * np.column_stack([-(1 - xi), -(1 + xi), 1 + xi, 1 - xi])
        jacobian = np.stack(
            [np.einsum("na,nak->nk", d_xi, x), np.einsum("na,nak->nk", d_eta, x)], axis=2
        )
        step = np.linalg.solve(jacobian, residual[..., None])[..., 0]
        local -= step
        if np.max(np.abs(step), initial=0.0) < 1e-13:
            break
    return local


def _ray_exit(
    x: np.ndarray, segments: np.ndarray, origin: np.ndarray, d: np.ndarray
) -> float | None:
    """First distance t > 0 at which origin + t d crosses a boundary segment (None: none)."""
    a, b = x[segments[:, 0]], x[segments[:, 1]]
    e = b - a
    denominator = d[0] * e[:, 1] - d[1] * e[:, 0]
    r = a - origin
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (r[:, 0] * e[:, 1] - r[:, 1] * e[:, 0]) / denominator
        s = (r[:, 0] * d[1] - r[:, 1] * d[0]) / denominator
    hit = (denominator != 0.0) & (t > 0.0) & (s >= -1e-12) & (s <= 1.0 + 1e-12)
    return float(t[hit].min()) if hit.any() else None
