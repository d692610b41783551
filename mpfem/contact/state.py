"""Contact state carried between increments and the result of one contact evaluation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from mpfem.contact.smooth import POINTS


@dataclass(frozen=True, eq=False)
class ContactState:
    """History of every slave (indexed like the boundary segments).

    Attributes
    ----------
    body_multiplier : (n_slaves, POINTS) augmented-Lagrangian multiplier of particle contact,
        MPa, at each Gauss point of the slave segment (smooth surface,
        :mod:`mpfem.contact.smooth`); the faceted surface uses column 0, the slave node.
    body_traction : (n_slaves, POINTS) tangential traction of particle contact at t_n, MPa
        (penalty friction history; 0 when out of contact), columns as body_multiplier.
    plane_multiplier : (n_slaves, n_planes, POINTS) multipliers of plane contact, MPa, at the
        Gauss points of each slave segment (2D smooth surface) or at the slave node (column 0:
        faceted 2D, and 3D).
    plane_traction : (n_slaves, n_planes, POINTS) tangential tractions of plane contact at t_n,
        MPa (the penalty stick / slip history; 3D: |t_T|, for reports only).

    One state serves the body pairs and all rigid planes (die walls and punches alike), the
    plane columns in the order the planes are given to :func:`mpfem.contact.contact_forces`.
    """

    body_multiplier: np.ndarray
    body_traction: np.ndarray
    plane_multiplier: np.ndarray
    plane_traction: np.ndarray

    @classmethod
    def initial(cls, n_slaves: int, n_planes: int) -> ContactState:
        """No contact history: all multipliers and tractions zero."""
        return cls(
            np.zeros((n_slaves, POINTS)),
            np.zeros((n_slaves, POINTS)),
            np.zeros((n_slaves, n_planes, POINTS)),
            np.zeros((n_slaves, n_planes, POINTS)),
        )

    def with_multipliers(self, result: ContactResult) -> ContactState:
        """The same history with the multipliers set to the pressures of ``result`` (Uzawa)."""
        return ContactState(
            result.body_pressure.copy(),
            self.body_traction,
            result.plane_pressure.copy(),
            self.plane_traction,
        )


@dataclass(frozen=True, eq=False)
class ContactResult:
    """Contact forces, tangent and diagnostics in one configuration.

    Attributes
    ----------
    force : (n_nodes, dim) contact force acting on every node, N per mm thickness.
    rows, cols, values : (k,) COO entries of the contact stiffness -d force / d x in global dofs
        (dof = dim node + component), N/mm per mm thickness; duplicates are to be summed. They
        add to the internal-force tangent: K = K_int + K_contact for r = f_int - f_ext - force.
    plane_reactions : (n_planes, dim) force the bodies exert on each plane, N per mm thickness.
    body_master : (n_slaves, POINTS) master segment of each slave Gauss point (smooth surface;
        faceted: column 0, the slave node), -1 when not in particle contact.
    body_gap, body_pressure, body_traction, body_coordinate : (n_slaves, POINTS) gap (mm),
        pressure and tangential traction (MPa) and local coordinate xi on the master segment.
    plane_gap, plane_pressure, plane_traction : (n_slaves, n_planes, POINTS) the same for the
        planes, columns as ContactState.plane_multiplier (the gap is computed for every pair
        within reach, +inf elsewhere; pressure and traction are 0 out of contact).
    max_penetration_fraction : largest penetration / local element size over active contacts.
    penalty_energy : sum over active contacts of w L p^2 / (2 eps_N), plus w L t_T^2 / (2 eps_T)
        for the penalty stick / slip law (its tangential spring), N mm per mm thickness (the
        stored penalty energy for lambda = 0).
    state_n : the state the result was computed from.
    augmented : whether the normal law is augmented-Lagrangian.
    pair_names : the surface pairs of the planes, in the order their forces were summed.
    pair_energy : penalty energy of each pair (the body pairs' share is penalty_energy less
        their sum), N mm per mm thickness.

    In 3D the forces are in N, the energies in N mm, and plane_traction holds |t_T|.
    """

    force: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    values: np.ndarray
    plane_reactions: np.ndarray
    body_master: np.ndarray
    body_gap: np.ndarray
    body_pressure: np.ndarray
    body_traction: np.ndarray
    body_coordinate: np.ndarray
    plane_gap: np.ndarray
    plane_pressure: np.ndarray
    plane_traction: np.ndarray
    max_penetration_fraction: float
    penalty_energy: float
    state_n: ContactState
    augmented: bool
    pair_names: tuple[str, ...] = ()
    pair_energy: tuple[float, ...] = ()

    def stiffness_matrix(self) -> sp.csr_matrix:
        """The contact stiffness as a (dim n_nodes, dim n_nodes) CSR matrix."""
        n = self.force.size
        return sp.coo_matrix((self.values, (self.rows, self.cols)), shape=(n, n)).tocsr()

    def next_state(self) -> ContactState:
        """State to carry into the next increment once this result is converged.

        Tangential tractions become the history; multipliers become the current pressures for
        the augmented-Lagrangian law and stay zero for the pure penalty.
        """
        if self.augmented:
            body_multiplier = self.body_pressure.copy()
            plane_multiplier = self.plane_pressure.copy()
        else:
            body_multiplier = self.state_n.body_multiplier
            plane_multiplier = self.state_n.plane_multiplier
        return ContactState(
            body_multiplier, self.body_traction.copy(), plane_multiplier, self.plane_traction.copy()
        )
