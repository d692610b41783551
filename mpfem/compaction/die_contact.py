"""The contacts of a compaction model in one configuration: particles, die walls and punches
through one call of the contact package (:func:`mpfem.contact.assemble.unchecked_contact_forces`),
and what the driver and the history read of them (punch and wall forces).

Forces are summed particles + walls + punches, in that order (part of the results' bits).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpfem.compaction.model import CompactionModel
from mpfem.contact import ContactResult, ContactState, tributary_lengths, tributary_measures
from mpfem.contact.assemble import check_nodes, check_time_increment, unchecked_contact_forces

# rows of the die's planes in a model with side walls (CompactionModel.plane_names)
LEFT_WALL, RIGHT_WALL, BOTTOM_PUNCH, TOP_PUNCH = range(4)


@dataclass(frozen=True, eq=False)
class ContactEvaluation:
    """All contact forces in one configuration.

    Attributes
    ----------
    force : (n_nodes, d) contact force on the nodes, N/mm (3D: N).
    rows, cols, values : COO tangent -d force / d x (empty without tangent).
    top_force, bottom_force : force of the compact along the punch axis (the last) on the top
        punch (upwards) and on the bottom punch (downwards), N/mm (3D: N), >= 0 in
        compression.
    wall_force : mean normal force on the two die walls, N/mm (0 without side walls).
    wall_friction_force : total punch-axis force of the compact on the walls, N/mm.
    max_penetration_fraction, penalty_energy : over all contacts.
    result : the ContactResult of particles and die planes (planes in the model's
        ``plane_names`` order).
    """

    force: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    values: np.ndarray
    top_force: float
    bottom_force: float
    wall_force: float
    wall_friction_force: float
    max_penetration_fraction: float
    penalty_energy: float
    result: ContactResult

    @property
    def states_n(self) -> ContactState:
        """The contact history the evaluation started from."""
        return self.result.state_n

    @property
    def body_pressure(self) -> np.ndarray:
        """(n_slaves,) particle contact pressure, MPa (read by ContactState.with_multipliers)."""
        return self.result.body_pressure

    @property
    def plane_pressure(self) -> np.ndarray:
        """(n_slaves, n_planes) die plane pressures, MPa (read by ContactState.with_multipliers)."""
        return self.result.plane_pressure

    def next_states(self, augmented: bool) -> ContactState:
        """History for the next increment: tractions become the history; the multipliers become
        the pressures (augmented Lagrangian) or stay as they were (pure penalty: zero)."""
        states = self.with_multipliers_if(augmented)
        return ContactState(
            states.body_multiplier,
            self.result.body_traction.copy(),
            states.plane_multiplier,
            self.result.plane_traction.copy(),
        )

    def with_multipliers_if(self, augmented: bool) -> ContactState:
        """states_n with multipliers updated from this evaluation when ``augmented``."""
        return self.states_n.with_multipliers(self.result) if augmented else self.states_n


def evaluate_contacts(
    model: CompactionModel,
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    height: float,
    states: ContactState,
    dt: float,
    tangent: bool,
) -> ContactEvaluation:
    """Contact forces of particles, walls and punches with the top punch at ``height`` (mm).

    ``nodes``, ``nodes_n`` (n, d) mm: current coordinates and those at the start of the step;
    ``states``: the history at t_n (:meth:`ContactState.initial` at the start); ``dt`` (s): the
    step duration; ``tangent``: also build the COO tangent. One contact evaluation serves all
    three surface pairs; forces are summed particles + walls + punches.
    """
    boundary = model.boundary
    # validated once here (tributary_lengths checks nodes_n); the contact then takes the fast
    # path, which computes the same numbers
    if model.dim == 2:
        lengths = tributary_lengths(boundary, nodes_n)
    else:
        lengths = tributary_measures(boundary, nodes_n)
    nodes_n = np.ascontiguousarray(nodes_n, dtype=np.float64)
    nodes = check_nodes(boundary, nodes, "nodes")
    check_time_increment(dt)
    result = unchecked_contact_forces(
        boundary, nodes, nodes_n, model.packed_die(height), lengths, model.settings, states, dt,
        tangent,
    )  # fmt: skip
    reactions = result.plane_reactions
    if model.side_walls:
        top, bottom = float(reactions[TOP_PUNCH, 1]), float(-reactions[BOTTOM_PUNCH, 1])
        wall_force = 0.5 * float(reactions[RIGHT_WALL, 0] - reactions[LEFT_WALL, 0])
        wall_friction_force = float(reactions[[LEFT_WALL, RIGHT_WALL], 1].sum())
    else:  # the punches are the only planes, along the last axis
        top, bottom = float(reactions[1, -1]), float(-reactions[0, -1])
        wall_force = wall_friction_force = 0.0
    return ContactEvaluation(
        force=result.force,
        rows=result.rows,
        cols=result.cols,
        values=result.values,
        top_force=top,
        bottom_force=bottom,
        wall_force=wall_force,
        wall_friction_force=wall_friction_force,
        max_penetration_fraction=result.max_penetration_fraction,
        penalty_energy=result.penalty_energy,
        result=result,
    )
