"""Explicit dynamics: central differences (velocity-Verlet form) with a lumped mass.

    v_{n+1/2} = v_n + (dt/2) a_n,   x_{n+1} = x_n + dt v_{n+1/2},
    a_{n+1} = f(x_{n+1}) / m,        v_{n+1} = v_{n+1/2} + (dt/2) a_{n+1},

second-order accurate and conditionally stable: dt <= 2 / omega_max. The element bound used by
:func:`stable_time_step` is dt_e = L_e / c per element with L_e = area / longest diagonal (the
LS-DYNA 2D characteristic length, h / sqrt 2 for a square of side h) and the plane-strain
dilatational wave speed c = sqrt((lambda + 2 mu) / rho); penalty springs k at nodes of mass m
add k / m to omega_max^2.

Hex8 (fully integrated, lumped mass): L_e = V / (sqrt 3 A_max), V the element volume and A_max
its largest face area (face area |d1 x d2| / 2 from the face diagonals), h / sqrt 3 for a cube
of side h. V / A_max alone (LS-DYNA's solid length) is the 1D bar's exact limit c dt / L = 1
only for nu = 0: the free cube's largest lumped-mass eigenvalue is (2 c / h)^2 x 1.86 at
nu = 0.3 and tends to (2 c sqrt 3 / h)^2 as nu -> 1/2 (all modes of the cube then travel at
c_d along its space diagonal), so the sqrt 3 makes the bound hold for every nu (tested on
cubes, flat and distorted hexahedra in tests/test_brick3d.py).

Quad9 (lumped masses 1/36 : 4/36 : 16/36 of a parallelogram's at corner, edge and centre
nodes): no length formula, the element's own largest eigenvalue instead,
omega_e^2 = lambda_max(M_e^-1 K_e) (:func:`element_frequencies`), with K_e the small-strain
plane-strain elastic stiffness of the element (3 x 3 Gauss) at the current nodes and M_e its
row-sum masses. By the element eigenvalue inequality (Irons & Treharne 1971; Belytschko, Liu
& Moran, "Nonlinear Finite Elements", sec. 6.3.3) the assembled mesh's largest frequency is
at most max_e omega_e. The F-bar Q9 is softer than the plain one in the small-strain elastic
range (its volumetric energy is that of a projection of the dilatation), so the plain
element's bound holds for it (tested on distorted and stretched Q9 in
tests/test_explicit_quad9.py).

One step is :func:`central_difference_step` (the explicit compaction solver takes its steps
there); :func:`central_difference` repeats it at a fixed dt.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpfem.element.mass import element_lumped_masses
from mpfem.element.measures import element_measures
from mpfem.element.shape import check_mesh_arrays
from mpfem.element.types import HEX8, QUAD4, QUAD9, ElementType
from mpfem.material.flow_stress import p_wave_modulus

# force(x_{n+1}, x_n, state_n) -> (net nodal force (n, dim) N, state_{n+1}, record)
ForceFunction = Callable[[np.ndarray, np.ndarray, Any], tuple[np.ndarray, Any, Any]]


class TimeStepError(ValueError):
    """A time step above the stable one, or not positive."""


@dataclass
class ExplicitResult:
    """Outcome of :func:`central_difference`.

    Attributes
    ----------
    positions, velocities : (n, dim) final x (mm) and v (mm/s).
    state : the force function's state after the last step.
    times : (n_steps + 1,) times, s (0 first).
    kinetic_energy : (n_steps + 1,) 1/2 v . M v at every step, N mm per mm thickness (2D).
    records : the force function's record of every step (the first from the start point).
    """

    positions: np.ndarray
    velocities: np.ndarray
    state: Any
    times: np.ndarray
    kinetic_energy: np.ndarray
    records: list


def hex_characteristic_lengths(nodes: np.ndarray, elements: np.ndarray) -> np.ndarray:
    """Hex8 element lengths L_e = V / (sqrt 3 A_max) (m,), mm (see the module docstring);
    nodes (n, 3) mm, elements (m, 8) in the HEX8 order."""
    volume = element_measures(HEX8, nodes, elements)
    xe = np.asarray(nodes, dtype=np.float64)[elements]  # (m, 8, 3)
    largest = np.zeros(len(elements))
    for face in HEX8.facets:
        d1 = xe[:, face[2]] - xe[:, face[0]]
        d2 = xe[:, face[3]] - xe[:, face[1]]
        largest = np.maximum(largest, 0.5 * np.linalg.norm(np.cross(d1, d2), axis=1))
    return volume / (np.sqrt(3.0) * largest)


def element_frequencies(
    nodes: np.ndarray,
    elements: np.ndarray,
    params: np.ndarray,
    element_masses: np.ndarray,
    element: ElementType = QUAD9,
) -> np.ndarray:
    """Largest squared angular frequency omega_e^2 = lambda_max(M_e^-1 K_e) (m,), 1/s^2, of
    every plane-strain element (module docstring).

    nodes : (n, 2) coordinates, mm (the configuration the stiffness is taken in).
    elements : (m, k) node numbers in the descriptor's order.
    params : (m, 9) packed material laws (E at index 1 in MPa, nu at 2).
    element_masses : (m, k) the row-sum masses of every element's nodes, tonne per mm
        (:func:`mpfem.element.mass.element_lumped_masses`).
    element : a plane element descriptor (default QUAD9).
    """
    nodes, elements = check_mesh_arrays(nodes, elements, element)
    params = np.asarray(params, dtype=float)
    k = element.nodes_per_element
    young, poisson = params[:, 1], params[:, 2]
    shear = young / (2.0 * (1.0 + poisson))
    lame = young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson))
    p_modulus = (lame + 2.0 * shear)[:, None, None]
    lame, shear = lame[:, None, None], shear[:, None, None]
    xe = nodes[elements]  # (m, k, 2)
    dn = element.natural_derivatives(element.gauss_points)  # (g, 2, k)
    stiffness = np.zeros((len(elements), 2 * k, 2 * k))
    for g in range(dn.shape[0]):
        jacobian = np.einsum("ra,mai->mri", dn[g], xe)  # dx_i / dxi_r
        det = jacobian[:, 0, 0] * jacobian[:, 1, 1] - jacobian[:, 0, 1] * jacobian[:, 1, 0]
        if np.any(det <= 0.0):
            raise TimeStepError(f"element {int(np.argmin(det))} has a non-positive Jacobian")
        # dN/dx_i = sum_r (J^-1)_ir dN/dxi_r with J_ri = dx_i / dxi_r
        bx = (jacobian[:, 1, 1, None] * dn[g][0] - jacobian[:, 0, 1, None] * dn[g][1]) / det[
            :, None
        ]
        by = (jacobian[:, 0, 0, None] * dn[g][1] - jacobian[:, 1, 0, None] * dn[g][0]) / det[
            :, None
        ]
        scale = (element.gauss_weights[g] * det)[:, None, None]
        xx = bx[:, :, None] * bx[:, None, :]
        yy = by[:, :, None] * by[:, None, :]
        xy = bx[:, :, None] * by[:, None, :]
        stiffness[:, 0::2, 0::2] += scale * (p_modulus * xx + shear * yy)
        stiffness[:, 1::2, 1::2] += scale * (p_modulus * yy + shear * xx)
        coupling = scale * (lame * xy + shear * np.swapaxes(xy, 1, 2))
        stiffness[:, 0::2, 1::2] += coupling
        stiffness[:, 1::2, 0::2] += np.swapaxes(coupling, 1, 2)
    root = 1.0 / np.sqrt(np.repeat(np.asarray(element_masses, dtype=float), 2, axis=1))
    scaled = stiffness * root[:, :, None] * root[:, None, :]
    return np.linalg.eigvalsh(scaled)[:, -1]


def stable_time_step(
    nodes: np.ndarray,
    elements: np.ndarray,
    params: np.ndarray,
    density: float | np.ndarray,
    node_mass: np.ndarray | None = None,
    spring_stiffness: np.ndarray | None = None,
    element: ElementType = QUAD4,
    element_masses: np.ndarray | None = None,
) -> float:
    """Critical central-difference time step, s (see the module docstring).

    Parameters
    ----------
    nodes : (n, d) coordinates, mm.
    elements : (m, 4) quads or (m, 8) hexahedra (``element`` HEX8).
    params : (m, 9) packed material laws (E at index 1, nu at 2), MPa.
    density : float or (m,), tonne/mm^3.
    node_mass, spring_stiffness : optional (n,) nodal masses (tonne/mm) and the stiffness of
        penalty springs acting on them (N/mm per mm; 3D N/mm), e.g. eps_N L at contact nodes.
    element : the element descriptor (QUAD4 default, QUAD9 or HEX8).
    element_masses : (m, 9) row-sum element masses (tonne per mm) for QUAD9, where the bound is
        the elements' own frequency (:func:`element_frequencies`); default: those of
        ``density`` at ``nodes``.
    """
    nodes, elements = check_mesh_arrays(nodes, elements, element)
    params = np.asarray(params, dtype=float)
    rho = np.broadcast_to(np.asarray(density, dtype=float), (elements.shape[0],))
    p_modulus = p_wave_modulus(params)
    if element is HEX8:
        length = hex_characteristic_lengths(nodes, elements)
        dt_element = float(np.min(length / np.sqrt(p_modulus / rho)))
    elif element is QUAD9:
        if element_masses is None:
            element_masses = element_lumped_masses(nodes, elements, rho, element)
        omega2_element = element_frequencies(nodes, elements, params, element_masses, element)
        dt_element = float(2.0 / np.sqrt(np.max(omega2_element)))
    else:
        xe = nodes[elements]
        d1, d2 = xe[:, 2] - xe[:, 0], xe[:, 3] - xe[:, 1]
        diagonal = np.maximum(np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1))
        area = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
        dt_element = float(np.min(area / diagonal / np.sqrt(p_modulus / rho)))
    omega2 = (2.0 / dt_element) ** 2
    if spring_stiffness is not None:
        if node_mass is None:
            raise TimeStepError("spring_stiffness needs node_mass")
        omega2 += float(np.max(np.asarray(spring_stiffness) / np.asarray(node_mass)))
    return 2.0 / np.sqrt(omega2)


def central_difference(
    force: ForceFunction,
    positions: np.ndarray,
    velocities: np.ndarray,
    mass: np.ndarray,
    time_step: float,
    n_steps: int,
    state: Any,
    critical_time_step: float | None = None,
) -> ExplicitResult:
    """Integrate M a = f(x) with central differences.

    Parameters
    ----------
    force : ForceFunction
        (x_{n+1}, x_n, state_n) -> (net force (n, dim) N, state_{n+1}, record); called once at
        the start with x_n = x_0 to get a_0.
    positions, velocities : (n, dim) initial x (mm) and v (mm/s).
    mass : (n,) lumped nodal masses, tonne (per mm thickness in 2D), > 0.
    time_step : dt, s, > 0.
    n_steps : number of steps, >= 1.
    state : initial state handed to ``force``.
    critical_time_step : if given, a time_step above it raises TimeStepError.

    Returns
    -------
    ExplicitResult
    """
    x = np.array(positions, dtype=float)
    v = np.array(velocities, dtype=float)
    m = np.asarray(mass, dtype=float)
    if x.ndim != 2 or v.shape != x.shape or m.shape != (x.shape[0],):
        raise ValueError(f"positions {x.shape}, velocities {v.shape}, mass {m.shape} disagree")
    if not np.all(m > 0.0):
        raise ValueError("every nodal mass must be > 0")
    if not (np.isfinite(time_step) and time_step > 0.0):
        raise TimeStepError(f"time_step must be positive, got {time_step!r}")
    if critical_time_step is not None and time_step > critical_time_step:
        raise TimeStepError(
            f"time_step {time_step:.4e} s exceeds the stable step {critical_time_step:.4e} s"
        )
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
    f, state, record = force(x, x, state)
    kinetic = np.empty(n_steps + 1)
    kinetic[0] = kinetic_energy(m, v)
    records = [record]
    dt = float(time_step)
    for step in range(1, n_steps + 1):
        x, v, f, state, record = central_difference_step(force, x, v, f, m, dt, state)
        kinetic[step] = kinetic_energy(m, v)
        records.append(record)
    times = dt * np.arange(n_steps + 1)
    return ExplicitResult(x, v, state, times, kinetic, records)


def central_difference_step(
    force: ForceFunction,
    positions: np.ndarray,
    velocities: np.ndarray,
    net_force: np.ndarray,
    mass: np.ndarray,
    time_step: float,
    state: Any,
    held: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, Any, Any]:
    """One central-difference step from t_n to t_n + dt (the update of the module docstring).

    The step of :func:`central_difference` and of the explicit compaction solver: both take
    their steps here (the compaction solver varies dt between steps). No input array is written
    into: the results are new arrays (a caller may keep the state before a step).

    Parameters
    ----------
    force : ForceFunction
        (x_{n+1}, x_n, state_n) -> (net force f_{n+1} (n, dim) N, state_{n+1}, record).
    positions, velocities, net_force : (n, dim) x_n (mm), v_n (mm/s) and f_n (N) at t_n.
    mass : (n,) lumped nodal masses, tonne (per mm thickness in 2D), > 0 (not checked here:
        this runs every step; :func:`central_difference` checks).
    time_step : dt, s.
    state : handed to ``force``.
    held : optional (n, dim) bool, the velocity components held at zero (a symmetry plane
        through the nodes: their coordinate stays where it is).

    Returns
    -------
    (x_{n+1}, v_{n+1}, f_{n+1}, state_{n+1}, record) : the new positions, velocities and net
    force, and what ``force`` returned besides the force.
    """
    m = mass[:, None]
    # the products in this order (a_n first; dt/2 f_{n+1} before the division) are the
    # compaction runs' since before this function held their step: results stay bit for bit
    v_half = velocities + 0.5 * time_step * (net_force / m)
    if held is not None:
        v_half[held] = 0.0
    x_new = positions + time_step * v_half
    f_new, state, record = force(x_new, positions, state)
    v_new = v_half + 0.5 * time_step * f_new / m
    if held is not None:
        v_new[held] = 0.0
    return x_new, v_new, f_new, state, record


def kinetic_energy(mass: np.ndarray, velocities: np.ndarray) -> float:
    """Kinetic energy 1/2 v . M v, N mm (per mm thickness in 2D), of (n,) masses (tonne) and
    (n, dim) velocities (mm/s)."""
    return 0.5 * float(np.sum(mass[:, None] * velocities * velocities))
