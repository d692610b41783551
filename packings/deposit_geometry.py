"""Geometry helpers of :mod:`packings.deposit`: the insertion column and the final tidy-up.

Lengths are in the caller's unit (the deposition works in mean diameters); the die cavity is
x in [0, width], y >= 0.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from packings.model import OVERLAP_TOLERANCE

FILL_FRACTION = 0.35  # solid fraction of the insertion column, well below jamming (~0.55)
INSERTION_GAP = 0.02  # clearance between inserted discs, units of the caller's length
CANDIDATES = 64  # positions tried at once per disc
MAX_TRIES = 40  # batches of candidates before the column is made taller
TIDY_OVERLAP = 0.1 * OVERLAP_TOLERANCE  # overlaps above this fraction of the smaller radius
MAX_SWEEPS = 200


def insert_column(
    radii: np.ndarray, width: float, rng: np.random.Generator
) -> tuple[np.ndarray, float]:
    """Random non-touching disc centres in a column of the die width, shape (N, 2).

    Discs are placed largest first (stable order), each at the first of uniformly drawn
    candidates that keeps ``INSERTION_GAP`` from every placed disc; when ``MAX_TRIES`` batches
    fail, the column grows by one largest diameter. Returns the centres and column height.
    """
    n = radii.size
    rmax = float(radii.max())
    height = max(float(np.pi * np.sum(radii**2)) / (width * FILL_FRACTION), 2.0 * rmax)
    centres = np.zeros((n, 2))
    placed = np.zeros(n, dtype=bool)
    for i in np.argsort(-radii, kind="stable"):
        r = float(radii[i])
        done = False
        while not done:
            for _ in range(MAX_TRIES):
                x = rng.uniform(r, width - r, CANDIDATES)
                y = rng.uniform(r, height - r, CANDIDATES)
                others, rad = centres[placed], radii[placed]
                dist = np.hypot(x[:, None] - others[:, 0], y[:, None] - others[:, 1])
                free = np.all(dist >= rad + r + INSERTION_GAP, axis=1)
                if free.any():
                    k = int(np.argmax(free))
                    centres[i] = (x[k], y[k])
                    placed[i] = done = True
                    break
            else:
                height += 2.0 * rmax
    return centres, height


def _clamp(centres: np.ndarray, radii: np.ndarray, width: float) -> None:
    centres[:, 0] = np.clip(centres[:, 0], radii, width - radii)
    centres[:, 1] = np.maximum(centres[:, 1], radii)


def tidy(centres: np.ndarray, radii: np.ndarray, width: float) -> tuple[np.ndarray, float]:
    """Clamp discs inside the die and push apart pairs overlapping by > ``TIDY_OVERLAP``.

    Each sweep moves both discs of every such pair half their overlap apart along the line of
    centres (then clamps again), until none is left or ``MAX_SWEEPS`` sweeps have run; the
    caller validates the result against the 1% tolerance.
    Returns the new centres, shape (N, 2), and the largest displacement.
    """
    c = np.array(centres, dtype=float)
    reach = 2.0 * float(radii.max())
    for _ in range(MAX_SWEEPS):
        _clamp(c, radii, width)
        pairs = cKDTree(c).query_pairs(reach, output_type="ndarray")
        if not len(pairs):
            break
        i, j = pairs[:, 0], pairs[:, 1]
        delta = c[j] - c[i]
        dist = np.hypot(delta[:, 0], delta[:, 1])
        overlap = radii[i] + radii[j] - dist
        bad = overlap > TIDY_OVERLAP * np.minimum(radii[i], radii[j])
        if not bad.any():
            break
        shift = (0.5 * overlap[bad] / dist[bad])[:, None] * delta[bad]
        np.add.at(c, i[bad], -shift)
        np.add.at(c, j[bad], shift)
    _clamp(c, radii, width)
    return c, float(np.hypot(*(c - centres).T).max())
