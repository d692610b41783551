"""Explicit-dynamics ingredients: mass scaling, stable time step, bulk viscosity.

Stable step (central differences): the element bound of :func:`mpfem.solver.explicit.
stable_time_step` (L_e / c_d, c_d the dilatational wave speed at the current density rho_0 A_0 / A)
with the penalty springs of contact: every boundary node gets k = 2 x factor x E* (a node may
press on a plane and on a particle at once, each spring at most factor x E*), and the linear
bulk viscosity b1 reduces it by sqrt(1 + b1^2) - b1 (Abaqus/Explicit theory manual 6.3.3).
The element bound holds for both explicit elements: for the one-point quad (Flanagan–Belytschko)
and for the F-bar 2x2-Gauss quad, whose largest lumped-mass eigenvalue stays below
(2 c_d / L_e)^2 on distorted, stretched quads (0.71 of it on a square; tested in
tests/test_compaction_units.py).

Bulk viscosity (Abaqus/Explicit): a pressure q = b1 rho c_d L eps_v' + rho (b2 L eps_v')^2
(the quadratic term in compression only) from the volumetric strain rate
eps_v' = (A - A_n) / (A_mid dt), L = sqrt(A), added to the mean stress: f_a = -q A b_a with the
mean gradient b_a of the one-point quad; here q is taken positive in compression.

Hex8 (3D single bodies): the element bound L_e / c_d with L_e = V / (sqrt 3 A_max)
(:func:`mpfem.solver.explicit.hex_characteristic_lengths`), current density rho_0 V_0 / V; the
penalty spring of a slave of tributary area A is eps_N A = factor E* sqrt(A), doubled as in
2D. Bulk viscosity: the same q with eps_v' = (V - V_n) / (V_mid dt) and L = V^(1/3), acting
as f_a = -q dV/dx_a, the exact derivative of the (Gauss-integrated, exact) element volume:
dV/dx_a,i = sum_g w_g cof(J_g)_ir dN_a/dxi_r.

Quad9 (2D, ``[mesh] order = 2``): the element bound is the element's own largest eigenvalue
of M_e^-1 K_e (:func:`mpfem.solver.explicit.element_frequencies`, K_e elastic at the current
nodes, M_e the element's row-sum masses of the scaled density in the initial mesh, which do not
change), with the penalty springs as in Q4. Bulk viscosity: the Hex8 form in 2D,
eps_v' = (A - A_n) / (A_mid dt), L = sqrt(A), f_a = -q dA/dx_a with the exact derivative of
the Gauss-integrated area (:func:`plane_area_gradients`; the 3 x 3 rule integrates the Q9's
det J exactly).

The P-wave modulus lambda + 2 mu is :func:`mpfem.material.flow_stress.p_wave_modulus`
(imported here, where the explicit stepper takes it with the other ingredients).

Mass scaling: a uniform density factor, or per-element factors (target / (safety dt_e))^2 >= 1
that bring every element's step up to a target, then a uniform factor if the penalty springs
still limit it.
"""

from __future__ import annotations

import numpy as np

from mpfem.compaction.model import CompactionModel
from mpfem.contact import tributary_measures
from mpfem.element.mass import element_lumped_masses, lumped_mass
from mpfem.element.measures import element_measures
from mpfem.element.types import HEX8, QUAD4, QUAD9, ElementType
from mpfem.material.flow_stress import p_wave_modulus
from mpfem.solver.explicit import (
    element_frequencies,
    hex_characteristic_lengths,
    stable_time_step,
)

# corner a's successor a + 1 and predecessor a - 1 around a quad (np.roll by -1 and +1)
NEXT_CORNER = np.array([1, 2, 3, 0])
PREVIOUS_CORNER = np.array([3, 0, 1, 2])


class QuadCorners:
    """Where the corner coordinates of quads lie in ``nodes.ravel()``, fixed for a mesh.

    ``x``, ``y``, ``x_next``, ``y_next``, ``x_previous``, ``y_previous`` are (m, 4) flat indices
    of the coordinates of corner a, a + 1 and a - 1 of every quad: gathered with ``take``, they
    give the arrays ``nodes[elements, 0]`` and its rolls (np.roll by -1 and +1 along the corners)
    hold, at a fraction of the cost of fancy indexing.
    """

    def __init__(self, elements: np.ndarray) -> None:
        elements = np.ascontiguousarray(elements, dtype=np.int64)
        self.elements = elements
        self.corners = elements.ravel()
        self.x = 2 * elements
        self.y = self.x + 1
        self.x_next = np.ascontiguousarray(self.x[:, NEXT_CORNER])
        self.y_next = np.ascontiguousarray(self.y[:, NEXT_CORNER])
        self.x_previous = np.ascontiguousarray(self.x[:, PREVIOUS_CORNER])
        self.y_previous = np.ascontiguousarray(self.y[:, PREVIOUS_CORNER])

    def gather(self, nodes: np.ndarray, which: tuple[str, ...]) -> list[np.ndarray]:
        """The corner coordinates (m, 4) of ``nodes`` (n, 2) named by ``which`` ("x", "y_next",
        ...), mm."""
        flat = np.ascontiguousarray(nodes, dtype=np.float64).ravel()
        return [flat.take(getattr(self, name)) for name in which]


def _shoelace(x, y, x_next, y_next) -> np.ndarray:
    """Signed areas (m,) from corner coordinates (m, 4) and those of the next corners."""
    terms = x * y_next - x_next * y
    # the terms added corner by corner: the order in which np.sum(terms, axis=1) adds them
    # (checked bit for bit), without the cost of its reduction over an axis of length 4
    return 0.5 * (((terms[:, 0] + terms[:, 1]) + terms[:, 2]) + terms[:, 3])


def element_time_steps(nodes, elements, params, density, element=QUAD4) -> np.ndarray:
    """Element bound L_e / c_d (m,), s, with L_e = area / longest diagonal (Q4) or
    V / (sqrt 3 A_max) (Hex8); Quad9: 2 / omega_e, the element's own largest frequency with
    its row-sum masses of ``density`` (module docstring)."""
    if element is QUAD9:
        masses = element_lumped_masses(nodes, elements, density, QUAD9)
        return 2.0 / np.sqrt(element_frequencies(nodes, elements, params, masses, QUAD9))
    if element is HEX8:
        length = hex_characteristic_lengths(nodes, elements)
        return length / np.sqrt(p_wave_modulus(params) / density)
    xe = nodes[elements]
    d1, d2 = xe[:, 2] - xe[:, 0], xe[:, 3] - xe[:, 1]
    diagonal = np.maximum(np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1))
    return (
        element_measures(QUAD4, nodes, elements)
        / diagonal
        / np.sqrt(p_wave_modulus(params) / density)
    )


def contact_springs(model: CompactionModel, nodes: np.ndarray | None = None) -> np.ndarray:
    """Penalty spring stiffness bound at every node, N/mm per mm (zero inside the bodies); 3D
    (N/mm) with the tributary areas at ``nodes`` (default: the initial mesh)."""
    boundary = model.boundary
    springs = np.zeros(model.mesh.n_nodes)
    factor = model.settings.normal.stiffness_factor
    if model.dim == 3:
        nodes = model.mesh.nodes if nodes is None else nodes
        area = tributary_measures(boundary, nodes)
        springs[boundary.slave_nodes] = 2.0 * factor * boundary.slave_modulus * np.sqrt(area)
        return springs
    modulus = boundary.body_modulus[boundary.segment_body]
    springs[boundary.slave_nodes] = 2.0 * factor * modulus
    return springs


def scaled_density(
    model: CompactionModel, factor: float, target: float, safety: float, bulk_linear: float
) -> np.ndarray:
    """Element densities (m,) tonne/mm^3 after mass scaling (uniform factor, or to a target dt)."""
    density = model.element_density * factor
    if target <= 0.0:
        return density
    mesh = model.mesh
    dt_e = element_time_steps(mesh.nodes, mesh.elements, model.params, density, model.element)
    reduction = np.sqrt(1.0 + bulk_linear**2) - bulk_linear
    density = density * np.maximum(1.0, (target / (safety * reduction * dt_e)) ** 2)
    mass = lumped_mass(mesh.nodes, mesh.elements, density, model.element)
    dt = safety * stable_step(model, mesh.nodes, density, mass, bulk_linear)
    return density * max(1.0, (target / dt) ** 2)


def stable_step(
    model: CompactionModel,
    nodes: np.ndarray,
    density: np.ndarray,
    mass: np.ndarray,
    bulk_linear: float,
    element_masses: np.ndarray | None = None,
) -> float:
    """Critical step (s) in the current configuration (see the module docstring).

    element_masses : Quad9 only, the row-sum element masses (m, 9) of ``density`` in the initial
        mesh (tonne per mm), when the caller keeps them (they do not change during a run);
        default: computed here."""
    mesh = model.mesh
    if model.element is HEX8:
        current = density * element_measures(HEX8, mesh.nodes, mesh.elements)
        current = current / element_measures(HEX8, nodes, mesh.elements)
        springs = contact_springs(model, nodes)
        dt = stable_time_step(nodes, mesh.elements, model.params, current, mass, springs, HEX8)
        return dt * (np.sqrt(1.0 + bulk_linear**2) - bulk_linear)
    if model.element is QUAD9:
        masses = element_masses
        if masses is None:
            masses = element_lumped_masses(mesh.nodes, mesh.elements, density, QUAD9)
        dt = stable_time_step(
            nodes, mesh.elements, model.params, density, mass, contact_springs(model), QUAD9,
            element_masses=masses,
        )  # fmt: skip
        return dt * (np.sqrt(1.0 + bulk_linear**2) - bulk_linear)
    current = density * element_measures(QUAD4, mesh.nodes, mesh.elements)
    current = current / element_measures(QUAD4, nodes, mesh.elements)
    dt = stable_time_step(nodes, mesh.elements, model.params, current, mass, contact_springs(model))
    return dt * (np.sqrt(1.0 + bulk_linear**2) - bulk_linear)


def bulk_viscosity_force(
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    elements: np.ndarray,
    density0: np.ndarray,
    area0: np.ndarray,
    modulus: np.ndarray,
    dt: float,
    linear: float,
    quadratic: float,
    areas_n: np.ndarray | None = None,
    with_areas: bool = False,
    corners: QuadCorners | None = None,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Nodal bulk-viscosity force (n, 2), N/mm, acting like an internal force (see module doc).

    density0, area0, modulus : (m,) initial density (tonne/mm^3), area (mm^2), P-wave modulus.
    areas_n : (m,) the signed areas at ``nodes_n`` (``element_measures(QUAD4, nodes_n,
        elements)``) when the caller has them (the explicit solver: the areas of its previous
        step), mm^2.
    with_areas : also return the signed areas (m,) at ``nodes``, mm^2 (the next step's areas_n).
    corners : ``QuadCorners(elements)``, when the caller keeps one for its mesh.
    """
    corners = QuadCorners(elements) if corners is None else corners
    x, y, x_next, y_next, x_previous, y_previous = corners.gather(
        nodes, ("x", "y", "x_next", "y_next", "x_previous", "y_previous")
    )
    area = _shoelace(x, y, x_next, y_next)
    area_n = element_measures(QUAD4, nodes_n, elements) if areas_n is None else areas_n
    rate = (area - area_n) / (0.5 * (area + area_n) * dt)
    rho = density0 * area0 / area
    length = np.sqrt(area)
    q = -linear * rho * np.sqrt(modulus / rho) * length * rate
    q += np.where(rate < 0.0, rho * (quadratic * length * rate) ** 2, 0.0)
    # A b_a = 1/2 [y_{a+1} - y_{a-1}, x_{a-1} - x_{a+1}]
    fx = -0.5 * q[:, None] * (y_next - y_previous)
    fy = -0.5 * q[:, None] * (x_previous - x_next)
    force = np.empty((nodes.shape[0], 2))
    force[:, 0] = np.bincount(corners.corners, fx.ravel(), minlength=nodes.shape[0])
    force[:, 1] = np.bincount(corners.corners, fy.ravel(), minlength=nodes.shape[0])
    if with_areas:
        return force, area
    return force


def hex_volume_gradients(nodes: np.ndarray, elements: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Volumes V (m,) mm^3 and their nodal derivatives dV/dx (m, 8, 3) mm^2 of Hex8 elements.

    V = sum_g w_g det J_g (exact for the trilinear hexahedron) and
    dV/dx_a,i = sum_g w_g cof(J_g)_ir dN_a/dxi_r, J_ir = dx_i/dxi_r.
    """
    xe = np.asarray(nodes, dtype=np.float64)[elements]  # (m, 8, 3)
    dn = HEX8.natural_derivatives(HEX8.gauss_points)  # (g, 3, 8)
    volume = np.zeros(len(elements))
    gradient = np.zeros(xe.shape)
    for g in range(dn.shape[0]):
        jacobian = np.einsum("ra,mai->mir", dn[g], xe)  # (m, i, r)
        c0, c1, c2 = jacobian[:, :, 0], jacobian[:, :, 1], jacobian[:, :, 2]
        cofactor = np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=2)
        weight = HEX8.gauss_weights[g]
        volume += weight * np.einsum("mi,mi->m", c0, cofactor[:, :, 0])
        gradient += weight * np.einsum("mir,ra->mai", cofactor, dn[g])
    return volume, gradient


def plane_area_gradients(
    element: ElementType, nodes: np.ndarray, elements: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Areas A (m,) mm^2 and their nodal derivatives dA/dx (m, k, 2) mm of plane elements
    (Quad9): A = sum_g w_g det J_g, exact when the rule integrates det J (3 x 3 Gauss for the
    biquadratic map), and dA/dx_a,i = sum_g w_g cof(J_g)_ir dN_a/dxi_r with
    cof(J) = [[J_11, -J_10], [-J_01, J_00]] for J_ir = dx_i/dxi_r."""
    xe = np.asarray(nodes, dtype=np.float64)[elements]  # (m, k, 2)
    dn = element.natural_derivatives(element.gauss_points)  # (g, 2, k)
    area = np.zeros(len(elements))
    gradient = np.zeros(xe.shape)
    for g in range(dn.shape[0]):
        jacobian = np.einsum("ra,mai->mir", dn[g], xe)  # (m, i, r)
        weight = element.gauss_weights[g]
        area += weight * (
            jacobian[:, 0, 0] * jacobian[:, 1, 1] - jacobian[:, 0, 1] * jacobian[:, 1, 0]
        )
        cofactor = np.stack(
            [
                np.stack([jacobian[:, 1, 1], -jacobian[:, 1, 0]], axis=1),
                np.stack([-jacobian[:, 0, 1], jacobian[:, 0, 0]], axis=1),
            ],
            axis=1,
        )  # (m, i, r)
        gradient += weight * np.einsum("mir,ra->mai", cofactor, dn[g])
    return area, gradient


def bulk_viscosity_force_solid(
    nodes: np.ndarray,
    nodes_n: np.ndarray,
    elements: np.ndarray,
    density0: np.ndarray,
    volume0: np.ndarray,
    modulus: np.ndarray,
    dt: float,
    linear: float,
    quadratic: float,
    volumes_n: np.ndarray | None = None,
    element: ElementType = HEX8,
) -> tuple[np.ndarray, np.ndarray]:
    """Nodal bulk-viscosity force (n, d), N (2D: N/mm), of Hex8 (or Quad9) elements and their
    volumes (areas) (m,) at ``nodes`` (the next step's ``volumes_n``), mm^3 (mm^2) (see the
    module docstring).

    density0, volume0, modulus : (m,) initial density (tonne/mm^3), volume (mm^3; 2D mm^2),
        P-wave modulus (MPa); volumes_n : (m,) the measures at ``nodes_n`` when the caller has
        them. element : HEX8 (default) or QUAD9.
    """
    if element is HEX8:
        volume, gradient = hex_volume_gradients(nodes, elements)
    else:
        volume, gradient = plane_area_gradients(element, nodes, elements)
    if volumes_n is None:
        volumes_n = element_measures(element, nodes_n, elements)
    rate = (volume - volumes_n) / (0.5 * (volume + volumes_n) * dt)
    rho = density0 * volume0 / volume
    length = np.cbrt(volume) if element.dim == 3 else np.sqrt(volume)
    q = -linear * rho * np.sqrt(modulus / rho) * length * rate
    q += np.where(rate < 0.0, rho * (quadratic * length * rate) ** 2, 0.0)
    element_force = -q[:, None, None] * gradient  # (m, k, d)
    force = np.empty((nodes.shape[0], element.dim))
    corners = elements.ravel()
    for i in range(element.dim):
        force[:, i] = np.bincount(corners, element_force[:, :, i].ravel(), minlength=len(nodes))
    return force, volume
