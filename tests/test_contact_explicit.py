"""Explicit dynamics: a frictionless elastic disc dropped on a rigid floor, lumped masses."""

import numpy as np
import pytest

from mpfem.contact import (
    ArctanCoulomb,
    ContactSettings,
    ContactState,
    RigidPlane,
    contact_boundary,
    contact_forces,
)
from mpfem.element import OnePointState, onepoint_quad_forces
from mpfem.element.mass import GRAM_PER_CUBIC_CENTIMETRE, lumped_mass
from mpfem.material import LinearHardening
from mpfem.mesh import mesh_packing
from mpfem.solver.explicit import TimeStepError, central_difference, stable_time_step
from packings.model import Die, Packing

E, NU = 1000.0, 0.3
LAW = LinearHardening(youngs_modulus=E, poisson_ratio=NU, yield_stress=1e6, hardening_modulus=0.0)
DENSITY = 2.0 * GRAM_PER_CUBIC_CENTIMETRE
GRAVITY = 9810.0  # mm/s^2


def drop_problem():
    """Disc R = 0.5 mm (fineness 10), lowest node 5 um above the floor, falling at 5 m/s."""
    packing = Packing(Die(1.0, 1.0), [[0.5, 0.5]], [0.5], ["p"])
    mesh = mesh_packing(packing, fineness=10)
    boundary = contact_boundary(mesh, {"p": LAW})
    lowest = mesh.nodes[boundary.slave_nodes, 1].min()
    nodes = mesh.nodes - [0.0, lowest - 0.005]
    params = np.tile(LAW.pack(), (mesh.n_elements, 1))
    mass = lumped_mass(nodes, mesh.elements, DENSITY)
    floor = [RigidPlane("floor", (0.0, 0.0), (0.0, 1.0))]
    settings = ContactSettings()
    return mesh, boundary, nodes, params, mass, floor, settings


def test_lumped_mass_sums_to_body_mass():
    """Row-sum lumping conserves mass: total = density x meshed area to round-off (1e-12)."""
    mesh, _, nodes, _, mass, _, _ = drop_problem()
    assert abs(mass.sum() / (DENSITY * mesh.body_areas().sum()) - 1) < 1e-12
    with pytest.raises(ValueError, match="density"):
        lumped_mass(nodes, mesh.elements, -1.0)


def test_drop_conserves_energy():
    """Impact and rebound: kinetic + strain (internal work, trapezoidal) + penalty + gravity
    potential stays within 1% of its initial value (the issue's figure) at every step, with
    dt = 0.5 of the stable step (elements and penalty springs together). Central differences
    conserve a nearby energy with an O(dt^2 omega^2) oscillation (measured 1.2e-3); a spurious
    contact force (wrong sign, non-conservative) or a step beyond stability breaks 1%."""
    mesh, boundary, nodes, params, mass, floor, settings = drop_problem()
    # penalty spring of a slave node: eps_N L = factor E* (N/mm per mm thickness)
    springs = np.zeros(mesh.n_nodes)
    springs[boundary.slave_nodes] = settings.normal.stiffness_factor * E / (1 - NU**2)
    critical = stable_time_step(nodes, mesh.elements, params, DENSITY, mass, springs)
    dt = 0.5 * critical
    gravity = np.zeros_like(nodes)
    gravity[:, 1] = -GRAVITY * mass

    def force(x, x_n, state):
        element_state, contact_state, f_int_n, work = state
        f_int, _, element_state = onepoint_quad_forces(
            x, x_n, mesh.elements, params, element_state, dt
        )
        contact = contact_forces(boundary, x, x_n, floor, settings, contact_state, dt, False)
        work += 0.5 * float(np.sum((f_int_n + f_int) * (x - x_n)))
        potential = float(np.sum(mass * GRAVITY * x[:, 1]))
        record = (work, contact.penalty_energy, potential, -contact.plane_reactions[0, 1])
        return gravity + contact.force - f_int, (element_state, contact_state, f_int, work), record

    state = (
        OnePointState.initial(mesh.n_elements),
        ContactState.initial(boundary.n_segments, 1),
        np.zeros_like(nodes),
        0.0,
    )
    velocity = np.zeros_like(nodes)
    velocity[:, 1] = -5000.0
    steps = 1400
    result = central_difference(force, nodes, velocity, mass, dt, steps, state, critical)
    work, penalty, potential, reaction = (np.array(r) for r in zip(*result.records, strict=True))
    total = result.kinetic_energy + work + penalty + potential
    assert reaction.max() > 0 and reaction[-1] == 0.0  # impact happened and is over
    assert result.velocities[:, 1].mean() > 0  # rebounding
    assert np.abs(total / total[0] - 1).max() < 0.01
    with pytest.raises(TimeStepError, match="exceeds"):
        central_difference(force, nodes, velocity, mass, 1.1 * critical, 1, state, critical)


def test_oblique_impact_with_friction_closes_the_energy_balance():
    """Two discs (R = 0.5 mm, fineness 10) meeting at 10 m/s with their centres offset by 0.4 mm
    across the line of approach, arctan friction mu = 0.3 (v_c = 50 mm/s, 1% of the speed),
    default smooth body contact: kinetic + strain + penalty + friction dissipation stays within
    1% of the initial energy (the issue's figure; measured 5.2e-4, the O(dt^2) oscillation of
    central differences), the friction dissipates (measured 5.4% of the energy), and every
    step's friction work is dissipative: the friction part of the contact forces at x_{n+1},
    times the step x_{n+1} - x_n, is <= 0. That last check is exact (round-off 1e-14 of the
    energy): the smooth contact's slip is the relative motion the forces do work on, so each
    Gauss point dissipates -w J t_T dg_T >= 0. The friction force is the difference of the
    contact forces with and without friction at the same configuration (the pressure does not
    depend on friction); its work over a step is trapezoidal, as the strain work's."""
    packing = Packing(
        Die(2.2, 2.0), [[0.5, 0.5], [0.5 + np.sqrt(1.005**2 - 0.4**2), 0.9]], [0.5, 0.5], ["p", "p"]
    )
    mesh = mesh_packing(packing, fineness=10)
    boundary = contact_boundary(mesh, {"p": LAW})
    nodes = mesh.nodes.copy()
    params = np.tile(LAW.pack(), (mesh.n_elements, 1))
    mass = lumped_mass(nodes, mesh.elements, DENSITY)
    settings = ContactSettings(
        particle_friction=ArctanCoulomb(0.3, sliding_velocity=50.0), surface="smooth"
    )
    frictionless = ContactSettings(surface="smooth")
    springs = np.zeros(mesh.n_nodes)
    springs[boundary.slave_nodes] = settings.normal.stiffness_factor * E / (1 - NU**2)
    critical = stable_time_step(nodes, mesh.elements, params, DENSITY, mass, springs)
    dt = 0.5 * critical

    def force(x, x_n, state):
        element_state, contact_state, f_int_n, friction_n, work, dissipated = state
        f_int, _, element_state = onepoint_quad_forces(
            x, x_n, mesh.elements, params, element_state, dt
        )
        contact = contact_forces(boundary, x, x_n, [], settings, contact_state, dt, False)
        plain = contact_forces(boundary, x, x_n, [], frictionless, contact_state, dt, False)
        friction = contact.force - plain.force
        step_work = float(np.sum(friction * (x - x_n)))
        work += 0.5 * float(np.sum((f_int_n + f_int) * (x - x_n)))
        dissipated -= 0.5 * float(np.sum((friction_n + friction) * (x - x_n)))
        state = (element_state, contact.next_state(), f_int, friction, work, dissipated)
        active = np.count_nonzero(contact.body_pressure > 0)
        return (
            -f_int + contact.force,
            state,
            (work, contact.penalty_energy, dissipated, step_work, active),
        )

    state = (
        OnePointState.initial(mesh.n_elements),
        ContactState.initial(boundary.n_segments, 0),
        np.zeros_like(nodes),
        np.zeros_like(nodes),
        0.0,
        0.0,
    )
    velocity = np.zeros_like(nodes)
    velocity[:, 0] = np.where(mesh.node_body == 0, 5000.0, -5000.0)
    result = central_difference(force, nodes, velocity, mass, dt, 1200, state, critical)
    work, penalty, dissipated, step_work, active = (
        np.array(r) for r in zip(*result.records, strict=True)
    )
    initial = result.kinetic_energy[0]
    assert active.max() > 0 and active[-1] == 0  # the impact happened and is over
    assert dissipated[-1] > 0.02 * initial
    assert step_work.max() <= 1e-14 * initial
    total = result.kinetic_energy + work + penalty + dissipated
    assert np.abs(total / initial - 1).max() < 0.01
