"""Particle-particle contact: the contact package's search and kernel, with failed projections
dropped.

The narrow phase (:func:`mpfem.contact.find_contacts`) keeps a projection whose comparisons
all fail, so a smoothed-normal projection without a real root (NaN, possible for a slave about
an edge away from a flattened, non-convex face) is accepted and its NaN force spreads into the
residual. Until the search rejects it, this wrapper does what
:func:`mpfem.contact.contact_forces` does for particle pairs (no planes: walls and punches are
in :mod:`mpfem.compaction.plane_contact`) after setting such slaves to "no contact".
"""

from __future__ import annotations

import numpy as np

from mpfem.contact import (
    ContactBoundary,
    ContactResult,
    ContactSettings,
    ContactState,
    find_contacts,
)
from mpfem.contact.assemble import contact_kernel


def particle_contact_forces(
    boundary: ContactBoundary,
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    lengths: np.ndarray,
    settings: ContactSettings,
    state: ContactState,
    dt: float,
    tangent: bool,
) -> ContactResult:
    """Forces and COO tangent of all particle-particle contacts (two-pass node-to-segment).

    Parameters
    ----------
    boundary : ContactBoundary
    nodes, nodes_n : (n_nodes, 2) current and t_n coordinates, mm.
    lengths : (n_slaves,) tributary lengths at t_n, mm.
    settings : ContactSettings (the wall friction law is not used here).
    state : ContactState with zero planes.
    dt : increment duration, s, > 0.
    tangent : also return the tangent entries.
    """
    master, gap, _ = find_contacts(boundary, nodes, lengths, state.body_multiplier, settings)
    master[~np.isfinite(gap)] = -1
    n_slaves = boundary.n_segments
    entries = 100 * int(np.count_nonzero(master >= 0)) if tangent else 0
    force = np.zeros((boundary.n_nodes, 2))
    rows = np.empty(entries, dtype=np.int64)
    cols = np.empty(entries, dtype=np.int64)
    values = np.empty(entries)
    slave_out = np.zeros((n_slaves, 4))
    no_planes = np.zeros((n_slaves, 0))
    written, worst, energy = contact_kernel(
        nodes,
        nodes_n,
        boundary.segments,
        boundary.segment_previous,
        boundary.segment_next,
        boundary.segment_body,
        boundary.body_modulus,
        lengths,
        np.zeros((0, 4)),
        settings.normal.pack(),
        settings.particle_friction.pack(),
        settings.wall_friction.pack(),
        float(settings.two_pass_weight),
        float(dt),
        np.stack([state.body_multiplier, state.body_traction], axis=1),
        master,
        bool(tangent),
        force,
        rows,
        cols,
        values,
        np.zeros((0, 2)),
        slave_out,
        np.zeros((n_slaves, 0, 3)),
    )
    active = slave_out[:, 2] > 0.0
    return ContactResult(
        force=force,
        rows=rows[:written],
        cols=cols[:written],
        values=values[:written],
        plane_reactions=np.zeros((0, 2)),
        body_master=np.where(active, master, -1),
        body_gap=np.where(active, slave_out[:, 1], np.inf),
        body_pressure=slave_out[:, 2],
        body_traction=slave_out[:, 3],
        body_coordinate=slave_out[:, 0],
        plane_gap=no_planes,
        plane_pressure=no_planes,
        plane_traction=no_planes,
        max_penetration_fraction=float(worst),
        penalty_energy=float(energy),
        state_n=state,
        augmented=settings.augmented,
    )
