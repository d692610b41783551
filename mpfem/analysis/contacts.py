"""The contact network of a deformed compact: which bodies touch, the walls they touch, forces.

Two bodies are in contact when a boundary node of one lies within ``gap_tolerance`` of the
boundary of the other, or inside it (penalty contact lets bodies overlap slightly). A body
touches a die wall (left x = 0, right x = width, bottom punch y = 0, top punch y = cavity
height) when a boundary node lies within ``gap_tolerance`` of it or beyond it. Wall and punch
contacts count in the coordination number, as in cu-packings-2d.

Contact forces come from the nodal ``contact_force`` point field (N/mm) when the snapshot has it:
the force body A receives from B is the sum of the contact forces of A's nodes that touch B.
Without it, a proxy is given: the mean compressive pressure (MPa) of the touching nodes
(element pressure averaged to nodes within each body) times the contact length (mm), N/mm.
Without either field the forces are NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from mpfem.analysis.snapshots import AnalysisError, Snapshot

WALLS = ("left", "right", "bottom", "top")
# Default gap tolerance as a fraction of the median boundary segment length: it covers twice the
# chordal sag s^2 / (8 R) of polygonised discs that touch between nodes (0.1 s for 16 boundary
# segments, less for finer meshes) and stays far below one element, so bodies one element apart
# do not count.
GAP_TOLERANCE_FRACTION = 0.15
FORCE_SOURCES = ("contact_force", "pressure x length estimate", "unavailable")


@dataclass(frozen=True, eq=False)
class ContactNetwork:
    """The contact network of one snapshot: body pairs and die walls in contact, with forces.

    Attributes
    ----------
    n_bodies : int
        Number of bodies.
    pairs : ndarray of int, shape (n_contacts, 2)
        Bodies in contact, first < second.
    gap : ndarray, shape (n_contacts,)
        Smallest node-to-boundary distance of the pair, mm (0 when they overlap).
    length : ndarray, shape (n_contacts,)
        Contact length (boundary length of the touching nodes, mean of the two sides), mm.
    force : ndarray, shape (n_contacts,)
        Contact force magnitude, N/mm (see ``force_source``).
    wall_contact : ndarray of bool, shape (n_bodies, 4)
        Whether each body touches the left, right, bottom and top wall.
    wall_force : ndarray, shape (n_bodies, 4)
        Force on each body from each wall, N/mm (same source as ``force``).
    force_source : str
        ``"contact_force"`` (nodal solver forces), ``"pressure x length estimate"``, or
        ``"unavailable"`` (forces NaN).
    gap_tolerance : float
        Gap below which surfaces count as touching, mm.
    """

    n_bodies: int
    pairs: np.ndarray
    gap: np.ndarray
    length: np.ndarray
    force: np.ndarray
    wall_contact: np.ndarray
    wall_force: np.ndarray
    force_source: str
    gap_tolerance: float

    def coordination_numbers(
        self, walls: bool = True, load_carrying: bool = False, force_fraction: float = 0.01
    ) -> np.ndarray:
        """Contacts per body, shape (n_bodies,) int.

        Parameters
        ----------
        walls : bool
            Count die-wall and punch contacts (as the papers do).
        load_carrying : bool
            Count only contacts whose force exceeds ``force_fraction`` times the mean force of
            all particle-particle contacts.
        force_fraction : float
            Threshold of ``load_carrying``, dimensionless.
        """
        keep = np.ones(len(self.pairs), dtype=bool)
        keep_wall = self.wall_contact.copy()
        if load_carrying and self.force_source == FORCE_SOURCES[2]:
            raise AnalysisError("load-carrying contacts need contact forces or a pressure field")
        if load_carrying:
            threshold = force_fraction * (self.force.mean() if self.force.size else 0.0)
            keep = self.force > threshold
            keep_wall &= self.wall_force > threshold
        counts = np.bincount(self.pairs[keep].ravel(), minlength=self.n_bodies)
        if walls:
            counts = counts + keep_wall.sum(axis=1)
        return counts.astype(np.int64)

    def coordination_histogram(self, walls: bool = True) -> dict[int, int]:
        """Number of bodies with each coordination number, {CN: count}, CN ascending."""
        values, counts = np.unique(self.coordination_numbers(walls), return_counts=True)
        return {int(v): int(c) for v, c in zip(values, counts, strict=True)}


def default_gap_tolerance(snapshot: Snapshot) -> float:
    """``GAP_TOLERANCE_FRACTION`` times the median boundary segment length, mm."""
    segments = snapshot.boundary.segments
    if not len(segments):
        raise AnalysisError("the snapshot has no boundary segments")
    lengths = np.linalg.norm(np.diff(snapshot.nodes[segments], axis=1)[:, 0], axis=1)
    return GAP_TOLERANCE_FRACTION * float(np.median(lengths))


def contact_network(snapshot: Snapshot, gap_tolerance: float | None = None) -> ContactNetwork:
    """Body-body and body-wall contacts of a snapshot, with forces (see the module docstring).

    Parameters
    ----------
    snapshot : Snapshot
        With ``die_width`` and ``cavity_height`` known (walls are part of the contacts).
    gap_tolerance : float, optional
        Touching distance, mm; default :func:`default_gap_tolerance`.
    """
    width, height = snapshot.die()
    tol = default_gap_tolerance(snapshot) if gap_tolerance is None else float(gap_tolerance)
    if not np.isfinite(tol) or tol < 0.0:
        raise AnalysisError(f"gap_tolerance must be finite and >= 0, got {gap_tolerance}")
    x = snapshot.nodes
    boundary = snapshot.boundary
    tributary = _tributary_lengths(x, boundary.segments)
    nodal_force, source = _nodal_forces(snapshot)
    pressure = None
    if nodal_force is None and "pressure" in snapshot.cell_data:
        pressure = nodal_pressure(snapshot)
    elif nodal_force is None:
        source = FORCE_SOURCES[2]
    pairs, gaps, lengths, forces = [], [], [], []
    for a, b in _candidate_pairs(snapshot, tol):
        seg_a, seg_b = boundary.of_body(a), boundary.of_body(b)
        touch_a, gap_a = _touching_nodes(x, seg_a[:, 0], seg_b, tol)
        touch_b, gap_b = _touching_nodes(x, seg_b[:, 0], seg_a, tol)
        if not (touch_a.size or touch_b.size):
            continue
        pairs.append((a, b))
        gaps.append(min(gap_a, gap_b))
        lengths.append(0.5 * (tributary[touch_a].sum() + tributary[touch_b].sum()))
        if nodal_force is not None:
            f_a = np.linalg.norm(nodal_force[touch_a].sum(axis=0))
            f_b = np.linalg.norm(nodal_force[touch_b].sum(axis=0))
            forces.append(0.5 * (f_a + f_b))
        elif pressure is not None:
            both = np.concatenate([touch_a, touch_b])
            forces.append(max(pressure[both].mean(), 0.0) * lengths[-1])
        else:
            forces.append(np.nan)
    wall_contact, wall_force = _walls(
        snapshot, width, height, tol, tributary, nodal_force, pressure
    )
    return ContactNetwork(
        n_bodies=snapshot.n_bodies,
        pairs=np.array(pairs, dtype=np.int64).reshape(-1, 2),
        gap=np.array(gaps, dtype=float),
        length=np.array(lengths, dtype=float),
        force=np.array(forces, dtype=float),
        wall_contact=wall_contact,
        wall_force=wall_force,
        force_source=source,
        gap_tolerance=tol,
    )


def nodal_pressure(snapshot: Snapshot) -> np.ndarray:
    """Element ``pressure`` (MPa) averaged to nodes with area weights, shape (n_nodes,).

    Bodies have their own nodes, so the average never mixes particles.
    """
    pressure = snapshot.cell_field("pressure")
    weights = np.repeat(np.abs(snapshot.element_areas), 4)
    nodes = snapshot.quads.ravel()
    total = np.bincount(nodes, weights * np.repeat(pressure, 4), minlength=len(snapshot.nodes))
    mass = np.bincount(nodes, weights, minlength=len(snapshot.nodes))
    return total / np.where(mass > 0.0, mass, 1.0)


def _nodal_forces(snapshot: Snapshot) -> tuple[np.ndarray | None, str]:
    force = snapshot.point_data.get("contact_force")
    if force is None:
        return None, FORCE_SOURCES[1]
    force = np.asarray(force, dtype=float)[:, :2]
    if force.shape != (len(snapshot.nodes), 2):
        raise AnalysisError(f"point field 'contact_force' has shape {force.shape}")
    return force, FORCE_SOURCES[0]


def _tributary_lengths(x: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Half the length of the two boundary segments at each node, mm, shape (n_nodes,)."""
    length = np.linalg.norm(x[segments[:, 1]] - x[segments[:, 0]], axis=1)
    out = np.zeros(len(x))
    np.add.at(out, segments[:, 0], 0.5 * length)
    np.add.at(out, segments[:, 1], 0.5 * length)
    return out


def _candidate_pairs(snapshot: Snapshot, tol: float) -> list[tuple[int, int]]:
    """Body pairs whose boundary boxes, grown by ``tol``, overlap."""
    boundary = snapshot.boundary
    n = snapshot.n_bodies
    x = snapshot.nodes[boundary.segments[:, 0]]
    low = np.full((n, 2), np.inf)
    high = np.full((n, 2), -np.inf)
    np.minimum.at(low, boundary.segment_body, x)
    np.maximum.at(high, boundary.segment_body, x)
    centre, half = 0.5 * (low + high), 0.5 * (high - low)
    reach = float(2.0 * np.linalg.norm(half, axis=1).max() + tol)
    candidates = cKDTree(centre).query_pairs(reach, output_type="ndarray")
    overlap = np.all(
        np.abs(centre[candidates[:, 0]] - centre[candidates[:, 1]])
        <= half[candidates[:, 0]] + half[candidates[:, 1]] + tol,
        axis=1,
    )
    return sorted((int(a), int(b)) for a, b in candidates[overlap])


def _touching_nodes(
    x: np.ndarray, nodes: np.ndarray, segments: np.ndarray, tol: float
) -> tuple[np.ndarray, float]:
    """Nodes within ``tol`` of the closed boundary ``segments`` or inside it; smallest gap, mm."""
    p = x[nodes][:, None, :]
    a, b = x[segments[:, 0]][None], x[segments[:, 1]][None]
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-300), 0, 1)
    distance = np.linalg.norm(p - (a + t[..., None] * ab), axis=2).min(axis=1)
    # crossing number of a ray towards +x: odd means the node lies inside the other body
    ya, yb = a[..., 1], b[..., 1]
    straddle = (ya > p[..., 1]) != (yb > p[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[..., 0] + (p[..., 1] - ya) * ab[..., 0] / (yb - ya)
    inside = (np.sum(straddle & (x_cross > p[..., 0]), axis=1) % 2) == 1
    distance = np.where(inside, 0.0, distance)
    touching = distance <= tol
    return nodes[touching], float(distance.min())


def _walls(snapshot, width, height, tol, tributary, nodal_force, pressure):
    """Wall contact flags and forces, each (n_bodies, 4) in the order of WALLS."""
    boundary = snapshot.boundary
    nodes = boundary.segments[:, 0]
    body = boundary.segment_body
    x = snapshot.nodes[nodes]
    near = np.column_stack(
        [x[:, 0] <= tol, x[:, 0] >= width - tol, x[:, 1] <= tol, x[:, 1] >= height - tol]
    )
    n = snapshot.n_bodies
    contact = np.zeros((n, 4), dtype=bool)
    force = np.zeros((n, 4))
    for wall in range(4):
        hit = near[:, wall]
        contact[body[hit], wall] = True
        if nodal_force is not None:
            vectors = nodal_force[nodes[hit]]
            sums = np.column_stack(
                [np.bincount(body[hit], vectors[:, k], minlength=n) for k in (0, 1)]
            )
            force[:, wall] = np.linalg.norm(sums, axis=1)
        elif pressure is None:
            force[:, wall] = np.nan
        else:
            length = np.bincount(body[hit], tributary[nodes[hit]], minlength=n)
            count = np.bincount(body[hit], minlength=n)
            mean_p = np.bincount(body[hit], pressure[nodes[hit]], minlength=n)
            mean_p = mean_p / np.where(count > 0, count, 1)
            force[:, wall] = np.maximum(mean_p, 0.0) * length
    return contact, force
