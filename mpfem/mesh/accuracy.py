"""Measured accuracy of the structured disc meshes: fineness -> punch-pressure error.

Measured with ``python -u benchmarks/bench_speed_accuracy.py [--rotation R] --no-explicit``
(2026-12-13) on the 16-disc tetragonal Cu compact of examples/cu_tetragonal16.toml pressed to
rho = 0.96 by the implicit solver with increments of at most 0.02 mm: the largest relative
error of the punch pressure at rho = 0.80, 0.85, 0.90, 0.95 (meshed-area density) against the
run at fineness 24 with the same mesh rotation. One table per charted ``[mesh] rotation``.

Rotation 0 (a node of every disc at 0, 90, 180, 270 degrees) makes every contact of the lattice
start vertex against vertex; node-to-segment contact then engages in jumps and P(rho) rises in
steps of up to 50% whose densities move with the mesh, so the error does not fall with the
fineness (fineness 20 is 9.8% off fineness 24, fineness 32 5.4%). A quarter-spacing turn puts
each vertex of one disc opposite the middle of its neighbour's facet: P(rho) is smooth and the
error falls with the fineness. The implicit solver does not converge on turned meshes coarser
than fineness 12 with its default 20 Newton iterations (the turned polygons start a few
micrometres apart, and the loose compact's first contacts do not settle), so the table for
rotation 0.25 begins at 12. Random packings have contacts in every direction, where neither
table's numbers apply; they are the best figures measured, on the worst case for the mesh.
"""

from __future__ import annotations

import numpy as np

# fineness of the reference runs of the tables
REFERENCE_FINENESS = 24.0
# rotation (fraction of the boundary node spacing) -> {fineness: largest relative error}
ACCURACY_TABLES: dict[float, dict[float, float]] = {
    0.0: {
        6.0: 0.4659,
        8.0: 0.2150,
        10.0: 0.1488,
        12.0: 0.1421,
        16.0: 0.2146,
        20.0: 0.0980,
    },
    # fineness 32 differs from 24 by up to 2.13%; 6, 8, 10 did not converge (implicit)
    0.25: {
        12.0: 0.0530,
        16.0: 0.0300,
        20.0: 0.0168,
    },
}
# The scene defaults (mpfem.scene.MeshSpec) follow from these tables: the cheapest charted
# setting within 2% is fineness 20 at rotation 0.25; the turn is the default from
# TURNED_FROM_FINENESS on, where the implicit solver converges on turned meshes.
DEFAULT_FINENESS = 20.0
DEFAULT_ROTATION = 0.25
TURNED_FROM_FINENESS = 12.0


def default_rotation(fineness: float) -> float:
    """The [mesh] rotation a scene gets when it names none: DEFAULT_ROTATION from fineness
    TURNED_FROM_FINENESS on, 0 below (where turned meshes stall the implicit solver)."""
    return DEFAULT_ROTATION if fineness >= TURNED_FROM_FINENESS else 0.0


def accuracy_table(rotation: float = 0.0) -> dict[float, float] | None:
    """The measured fineness -> error table of a mesh ``rotation``, None where none was
    measured."""
    return ACCURACY_TABLES.get(float(rotation))


def expected_error(fineness: float, rotation: float = 0.0) -> float | None:
    """Largest relative punch-pressure error at ``fineness`` and ``rotation``, interpolated
    linearly in the measured table (None outside its range or for an unmeasured rotation)."""
    table = accuracy_table(rotation)
    if not table:
        return None
    measured = sorted(table)
    if not measured[0] <= fineness <= measured[-1]:
        return None
    return float(np.interp(fineness, measured, [table[f] for f in measured]))


def cheapest_fineness(accuracy: float, rotation: float = 0.0) -> float | None:
    """The smallest measured fineness at ``rotation`` whose error is within ``accuracy``
    (relative, 0.02 = 2%); None if none is, or the rotation was not measured."""
    table = accuracy_table(rotation) or {}
    within = [f for f in sorted(table) if table[f] <= accuracy]
    return within[0] if within else None


def best_charted(accuracy: float) -> tuple[float, float, float] | None:
    """The cheapest (rotation, fineness, error) over all measured tables that is within
    ``accuracy``, the smallest fineness first; None if no table reaches it."""
    found = []
    for rotation in sorted(ACCURACY_TABLES):
        fineness = cheapest_fineness(accuracy, rotation)
        if fineness is not None:
            found.append((fineness, rotation, ACCURACY_TABLES[rotation][fineness]))
    if not found:
        return None
    fineness, rotation, error = min(found)
    return rotation, fineness, error
