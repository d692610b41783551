"""The explicit solver's Quad9 ingredients: stable step, bulk viscosity, lumped masses.

The stable step of a Quad9 mesh is the element eigenvalue bound dt = 2 / max_e omega_e with
omega_e^2 = lambda_max(M_e^-1 K_e) (mpfem.solver.explicit.element_frequencies), K_e the plain
Q9's small-strain elastic stiffness, M_e its row-sum masses. These tests prove the bound by an
independent stiffness (the element kernel's own tangent), show that it bounds the F-bar Q9 the
solver integrates and the assembled disc, and check the Gauss-integrated bulk viscosity's
area gradient. The whole explicit Q9 run is in tests/test_compaction_quad9.py.
"""

import numpy as np
import pytest

import packings
from mpfem.compaction import CompactionError
from mpfem.compaction.dynamics import bulk_viscosity_force_solid, plane_area_gradients
from mpfem.compaction.explicit import explicit_element
from mpfem.compaction.model import build_model
from mpfem.element import QuadState, fbar_quad_forces
from mpfem.element.mass import element_lumped_masses, lumped_mass
from mpfem.element.measures import element_measures
from mpfem.element.types import QUAD9
from mpfem.mesh.disc import structured_unit_disc_quad9
from mpfem.scene import build_scene, paper_material
from mpfem.solver.explicit import element_frequencies, stable_time_step

CU = paper_material("cu-packings-2d", "Cu")
DENSITY = 8.96e-9  # tonne/mm^3
# the reference Q9 in the node order of QUAD9: corners, mid-edge nodes, centre
REFERENCE = np.array(
    [[-1, -1], [1, -1], [1, 1], [-1, 1], [0, -1], [1, 0], [0, 1], [-1, 0], [0, 0]], dtype=float
)
ONE = np.arange(9)[None, :]


def distorted_elements(count: int, seed: int) -> list[np.ndarray]:
    """``count`` Q9 of half-size 1/2, their nodes moved by up to 0.1, stretched to an aspect
    of up to 1 : 0.3 and rotated at random (mm)."""
    rng = np.random.default_rng(seed)
    shapes = []
    for _ in range(count):
        stretch = np.array([1.0, rng.uniform(0.3, 1.0)])
        angle = rng.uniform(0.0, 2.0 * np.pi)
        turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        shapes.append(((0.5 * REFERENCE + rng.uniform(-0.1, 0.1, (9, 2))) * stretch) @ turn.T)
    return shapes


def largest_eigenvalue(stiffness: np.ndarray, masses: np.ndarray) -> float:
    """lambda_max(M^-1 K) for a lumped (diagonal) M given per node (2 dofs each)."""
    inverse = 1.0 / np.repeat(masses, 2)
    return float(np.max(np.linalg.eigvals(stiffness * inverse[:, None]).real))


def test_element_frequency_is_that_of_the_plain_q9_kernel():
    """element_frequencies builds K_e itself (numpy, B^T D B at the 3 x 3 Gauss points); the
    plain (fbar=False) Q9 kernel's tangent at the undeformed state of an elastic material is
    the same matrix by an independent implementation (numba, finite-strain update with dt =
    1e-9 s): the largest eigenvalues agree to round-off (1e-10) on 50 distorted elements."""
    params = CU.law.pack()[None, :]
    for nodes in distorted_elements(50, seed=3):
        masses = element_lumped_masses(nodes, ONE, DENSITY, QUAD9)
        bound = element_frequencies(nodes, ONE, params, masses)[0]
        plain = fbar_quad_forces(
            nodes, nodes, ONE, params, QuadState.initial(1, 9), 1e-9, fbar=False, element=QUAD9
        )
        assert largest_eigenvalue(plain.stiffness[0], masses[0]) == pytest.approx(bound, rel=1e-10)


def test_fbar_q9_frequency_is_below_the_element_bound():
    """The explicit solver integrates the F-bar Q9, whose small-strain volumetric energy is
    that of a projection of the dilatation (no more than the plain element's): its largest
    lumped-mass eigenvalue stays below the plain element's bound on 200 distorted, stretched
    elements. A bound, no tolerance (the worst ratio measured is 0.986)."""
    params = CU.law.pack()[None, :]
    worst = 0.0
    for nodes in distorted_elements(200, seed=11):
        masses = element_lumped_masses(nodes, ONE, DENSITY, QUAD9)
        bound = element_frequencies(nodes, ONE, params, masses)[0]
        fbar = fbar_quad_forces(nodes, nodes, ONE, params, QuadState.initial(1, 9), 1e-9,
                                element=QUAD9)  # fmt: skip
        worst = max(worst, largest_eigenvalue(fbar.stiffness[0], masses[0]) / bound)
    assert worst < 1.0


@pytest.mark.parametrize(("divisions", "layers"), [(2, 1), (4, 2)])
def test_stable_step_bounds_the_assembled_q9_disc(divisions, layers):
    """The element eigenvalue inequality: the assembled F-bar Q9 disc (lumped masses summed
    over the elements) has its largest frequency below the largest element bound, so the step
    stable_time_step gives is stable for the mesh; and it is not needlessly small: at least
    0.6 of the disc's own critical step 2 / omega_max (measured 0.72 and 0.75, as the Q4's
    bound on squares, 0.71 of its element limit)."""
    disc = structured_unit_disc_quad9(divisions, layers)
    nodes, elements = np.array(disc.nodes), np.array(disc.elements)
    params = np.tile(CU.law.pack(), (len(elements), 1))
    fbar = fbar_quad_forces(nodes, nodes, elements, params, QuadState.initial(len(elements), 9),
                            1e-9, element=QUAD9)  # fmt: skip
    stiffness = np.zeros((2 * len(nodes), 2 * len(nodes)))
    for dofs, block in zip(QUAD9.element_dofs(elements), fbar.stiffness, strict=True):
        stiffness[np.ix_(dofs, dofs)] += block
    critical = 2.0 / np.sqrt(
        largest_eigenvalue(stiffness, lumped_mass(nodes, elements, DENSITY, QUAD9))
    )
    bound = stable_time_step(nodes, elements, params, DENSITY, element=QUAD9)
    assert 0.6 * critical < bound <= critical


def test_area_gradients_of_the_q9():
    """plane_area_gradients: the Gauss-integrated area equals element_measures' (the same
    rule, round-off), is exact for a parabola-bounded element (the reference square with its
    top edge on y = 1 + t x^2 has the area 4 + 2 t / 3), and its nodal derivatives are
    those of central differences (the area is quadratic in the coordinates, so the difference
    quotient is exact up to round-off: 1e-9 of the gradient's size)."""
    t = 0.3
    nodes = REFERENCE.copy()
    nodes[:, 1] = np.where(nodes[:, 1] > 0, 1.0 + t * nodes[:, 0] ** 2, nodes[:, 1])
    area, _ = plane_area_gradients(QUAD9, nodes, ONE)
    assert area[0] == pytest.approx(element_measures(QUAD9, nodes, ONE)[0], rel=1e-14)
    assert area[0] == pytest.approx(4.0 + 2.0 * t / 3.0, rel=1e-14)
    for nodes in distorted_elements(5, seed=5):
        _, gradient = plane_area_gradients(QUAD9, nodes, ONE)
        step = 1e-4
        for a in range(9):
            for i in range(2):
                plus, minus = nodes.copy(), nodes.copy()
                plus[a, i] += step
                minus[a, i] -= step
                difference = (
                    element_measures(QUAD9, plus, ONE)[0] - element_measures(QUAD9, minus, ONE)[0]
                ) / (2 * step)
                assert difference == pytest.approx(gradient[0, a, i], abs=1e-9)


def test_q9_bulk_viscosity_resists_uniform_compression():
    """A Q9 square shrunk uniformly by s in a step dt carries the bulk-viscosity pressure q of
    the Abaqus form (mpfem.compaction.dynamics) and its nodal forces f_a = -q dA/dx_a: they
    sum to zero (a pressure inside a closed body), and by Euler's relation for the area,
    homogeneous of degree 2 in the coordinates, sum_a f_a . x_a = -2 q A (the power of the
    pressure under uniform expansion); both to round-off (1e-12)."""
    nodes_n = REFERENCE + 1.0
    shrink = 0.999
    nodes = nodes_n * shrink
    dt, rho0, modulus, area0 = 1e-6, 8.96e-9, 1.9e5, 4.0
    force, area = bulk_viscosity_force_solid(
        nodes, nodes_n, ONE, np.array([rho0]), np.array([area0]), np.array([modulus]), dt,
        0.06, 1.2, element=QUAD9,
    )  # fmt: skip
    assert area[0] == pytest.approx(area0 * shrink**2, rel=1e-12)
    rate = (area[0] - area0) / (0.5 * (area[0] + area0) * dt)
    rho = rho0 * area0 / area[0]
    length = np.sqrt(area[0])
    q = 0.06 * rho * np.sqrt(modulus / rho) * length * -rate + rho * (1.2 * length * rate) ** 2
    scale = q * area[0]
    np.testing.assert_allclose(force.sum(axis=0), 0.0, atol=1e-12 * scale)
    assert float(np.sum(force * nodes)) == pytest.approx(-2.0 * q * area[0], rel=1e-12)


def test_explicit_element_follows_the_mesh_and_refuses_a_onepoint_q9():
    """[solver] element = "auto" (the default) runs the one-point quad on Quad4 meshes and the
    F-bar on Quad9 ones; a one-point element asked for a Quad9 mesh is refused by name, with
    what to set instead (there is no one-point Q9), before any step."""
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")

    def model_and_options(order, element):
        scene = build_scene(
            "unused.json",
            {"Cu": CU},
            mesh={"fineness": 6, "order": order},
            loading={"target_density": 0.9},
            solver={"kind": "explicit", "element": element},
        )
        return build_model(scene, packing), scene.solver.options

    assert explicit_element(*model_and_options(1, "auto")) == "onepoint"
    assert explicit_element(*model_and_options(2, "auto")) == "fbar"
    assert explicit_element(*model_and_options(1, "fbar")) == "fbar"
    with pytest.raises(CompactionError, match='Quad9 model .* takes element = "fbar"'):
        explicit_element(*model_and_options(2, "onepoint"))
