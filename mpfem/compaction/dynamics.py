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

Mass scaling: a uniform density factor, or per-element factors (target / (safety dt_e))^2 >= 1
that bring every element's step up to a target, then a uniform factor if the penalty springs
still limit it.
"""

from __future__ import annotations

import numpy as np

from mpfem.compaction.model import CompactionModel
from mpfem.element.mass import lumped_mass
from mpfem.solver.explicit import stable_time_step


def p_wave_modulus(params: np.ndarray) -> np.ndarray:
    """Plane-strain P-wave modulus lambda + 2 mu per element, MPa, from packed laws (m, 9)."""
    young, poisson = params[:, 1], params[:, 2]
    return young * (1.0 - poisson) / ((1.0 + poisson) * (1.0 - 2.0 * poisson))


# corner a's successor a + 1 and predecessor a - 1 around a quad (np.roll by -1 and +1)
NEXT_CORNER = np.array([1, 2, 3, 0])
PREVIOUS_CORNER = np.array([3, 0, 1, 2])


def quad_areas(nodes: np.ndarray, elements: np.ndarray) -> np.ndarray:
    """Signed areas of quads (m,), mm^2 (shoelace)."""
    x = nodes[elements, 0]
    y = nodes[elements, 1]
    return _shoelace(x, y, x[:, NEXT_CORNER], y[:, NEXT_CORNER])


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


def element_time_steps(nodes, elements, params, density) -> np.ndarray:
    """Element bound L_e / c_d (m,), s, with L_e = area / longest diagonal."""
    xe = nodes[elements]
    d1, d2 = xe[:, 2] - xe[:, 0], xe[:, 3] - xe[:, 1]
    diagonal = np.maximum(np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1))
    return quad_areas(nodes, elements) / diagonal / np.sqrt(p_wave_modulus(params) / density)


def contact_springs(model: CompactionModel) -> np.ndarray:
    """Penalty spring stiffness bound at every node, N/mm per mm (zero inside the bodies)."""
    boundary = model.boundary
    springs = np.zeros(model.mesh.n_nodes)
    factor = model.settings.normal.stiffness_factor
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
    dt_e = element_time_steps(mesh.nodes, mesh.elements, model.params, density)
    reduction = np.sqrt(1.0 + bulk_linear**2) - bulk_linear
    density = density * np.maximum(1.0, (target / (safety * reduction * dt_e)) ** 2)
    mass = lumped_mass(mesh.nodes, mesh.elements, density)
    dt = safety * stable_step(model, mesh.nodes, density, mass, bulk_linear)
    return density * max(1.0, (target / dt) ** 2)


def stable_step(
    model: CompactionModel,
    nodes: np.ndarray,
    density: np.ndarray,
    mass: np.ndarray,
    bulk_linear: float,
) -> float:
    """Critical step (s) in the current configuration (see the module docstring)."""
    mesh = model.mesh
    current = density * quad_areas(mesh.nodes, mesh.elements) / quad_areas(nodes, mesh.elements)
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
    areas_n : (m,) the signed areas at ``nodes_n`` (``quad_areas(nodes_n, elements)``) when
        the caller has them (the explicit solver: the areas of its previous step), mm^2.
    with_areas : also return the signed areas (m,) at ``nodes``, mm^2 (the next step's areas_n).
    corners : ``QuadCorners(elements)``, when the caller keeps one for its mesh.
    """
    corners = QuadCorners(elements) if corners is None else corners
    x, y, x_next, y_next, x_previous, y_previous = corners.gather(
        nodes, ("x", "y", "x_next", "y_next", "x_previous", "y_previous")
    )
    area = _shoelace(x, y, x_next, y_next)
    area_n = quad_areas(nodes_n, elements) if areas_n is None else areas_n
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
