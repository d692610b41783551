"""The explicit step's fast paths compute the very numbers of the validated, general paths.

Bulk viscosity and quad areas with precomputed corner indices against their np.roll NumPy
twins, the particle contact on pre-validated inputs against ``contact_forces``, and the
directly packed die planes against ``pack_planes`` of the RigidPlanes: equal bit for bit
(``np.array_equal``, no tolerance), as the solver's histories must stay.
"""

import dataclasses

import numpy as np
import pytest
from cu_material import cu_scene

import packings
from mpfem.compaction import build_model
from mpfem.compaction.dynamics import QuadCorners, bulk_viscosity_force
from mpfem.compaction.model import NO_PLANES
from mpfem.contact import ContactState, RigidPlane, contact_forces, tributary_lengths
from mpfem.contact.assemble import unchecked_contact_forces
from mpfem.contact.rigid import pack_planes
from mpfem.contact.settings import ContactParameterError
from mpfem.element.measures import element_measures
from mpfem.element.types import QUAD4

SCENE = cu_scene(
    "unused.json",
    contact={"friction": 0.3, "wall_friction": 0.1},
    mesh={"fineness": 6},
    loading={"target_density": 0.9},
    solver={"kind": "explicit"},
)


@pytest.fixture(scope="module")
def model():
    return build_model(SCENE, packings.tetragonal(n=4, diameter=2.0, material="Cu"))


def _pressed(model, seed):
    """Nodes squeezed 8% vertically and the upper row of discs moved 0.15 mm down (the rows
    overlap), jittered, and a t_n beside them."""
    rng = np.random.default_rng(seed)
    mesh = model.mesh
    nodes = mesh.nodes * np.array([1.0, 0.92]) + 1e-3 * rng.standard_normal(mesh.nodes.shape)
    upper = mesh.body_centres[mesh.node_body, 1] > mesh.body_centres[:, 1].mean()
    nodes[upper, 1] -= 0.15
    return nodes, nodes + 1e-5 * rng.standard_normal(nodes.shape)


def _areas_twin(nodes, elements):
    x, y = nodes[elements, 0], nodes[elements, 1]
    return 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)


def _bulk_viscosity_twin(nodes, nodes_n, elements, density0, area0, modulus, dt, b1, b2):
    """The np.roll form of the bulk-viscosity force (mpfem.compaction.dynamics docstring)."""
    area, area_n = _areas_twin(nodes, elements), _areas_twin(nodes_n, elements)
    rate = (area - area_n) / (0.5 * (area + area_n) * dt)
    rho = density0 * area0 / area
    length = np.sqrt(area)
    q = -b1 * rho * np.sqrt(modulus / rho) * length * rate
    q += np.where(rate < 0.0, rho * (b2 * length * rate) ** 2, 0.0)
    x, y = nodes[elements, 0], nodes[elements, 1]
    fx = -0.5 * q[:, None] * (np.roll(y, -1, axis=1) - np.roll(y, 1, axis=1))
    fy = -0.5 * q[:, None] * (np.roll(x, 1, axis=1) - np.roll(x, -1, axis=1))
    force = np.zeros((nodes.shape[0], 2))
    force[:, 0] = np.bincount(elements.ravel(), fx.ravel(), minlength=nodes.shape[0])
    force[:, 1] = np.bincount(elements.ravel(), fy.ravel(), minlength=nodes.shape[0])
    return force


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bulk_viscosity_and_areas_equal_their_roll_twins_bit_for_bit(model, seed):
    nodes, nodes_n = _pressed(model, seed)
    elements = model.mesh.elements
    m = elements.shape[0]
    density0 = np.full(m, 8.96e-9)
    area0 = element_measures(QUAD4, model.mesh.nodes, elements)
    modulus = np.full(m, 1.6e5)
    assert np.array_equal(element_measures(QUAD4, nodes, elements), _areas_twin(nodes, elements))
    args = (nodes, nodes_n, elements, density0, area0, modulus, 3e-8, 0.06, 1.2)
    expected = _bulk_viscosity_twin(*args)
    corners = QuadCorners(elements)
    force, areas = bulk_viscosity_force(
        *args, element_measures(QUAD4, nodes_n, elements), with_areas=True, corners=corners
    )
    assert np.array_equal(force, expected)
    assert np.array_equal(areas, _areas_twin(nodes, elements))
    assert np.array_equal(bulk_viscosity_force(*args), expected)


@pytest.mark.parametrize("tangent", [False, True])
def test_unchecked_particle_contact_equals_contact_forces(model, tangent):
    nodes, nodes_n = _pressed(model, 3)
    boundary = model.boundary
    state = ContactState.initial(boundary.n_segments, 0)
    checked = contact_forces(boundary, nodes, nodes_n, (), model.settings, state, 3e-8, tangent)
    lengths = tributary_lengths(boundary, nodes_n)
    fast = unchecked_contact_forces(
        boundary, nodes, nodes_n, NO_PLANES, lengths, model.settings, state, 3e-8, tangent
    )
    assert np.count_nonzero(checked.body_master >= 0) > 0  # the squeeze makes contacts
    for field in dataclasses.fields(checked):
        a, b = getattr(checked, field.name), getattr(fast, field.name)
        if isinstance(a, np.ndarray):
            assert np.array_equal(a, b), field.name
        elif field.name != "state_n":
            assert a == b, field.name


def test_packed_die_planes_equal_pack_planes_and_refuse_a_non_finite_punch(model):
    walls = pack_planes(
        [
            RigidPlane("left_wall", (0.0, 0.0), (1.0, 0.0)),
            RigidPlane("right_wall", (model.width, 0.0), (-1.0, 0.0)),
        ],
        2,
    )
    punches = pack_planes(
        [
            RigidPlane("bottom_punch", (0.0, 0.0), (0.0, 1.0)),
            RigidPlane("top_punch", (0.0, 3.7), (0.0, -1.0)),
        ],
        2,
    )
    assert np.array_equal(model.wall_planes, walls)
    assert np.array_equal(model.punch_planes(3.7), punches)
    with pytest.raises(ContactParameterError, match="top_punch"):
        model.punch_planes(np.nan)
