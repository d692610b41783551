"""Internal-force throughput of the quad kernels (stress update included), one core.

Mesh: 1e5 mildly distorted elements (316 x 316 block of 1 mm^2 squares, interior nodes moved
by up to 20% of the size). Three regimes: Cu power law (paper cu-release-2d) and linear
hardening, each with a 2% compression + shear increment from a pre-strained state so that every
point is plastic, and an elastic increment (1e-4 strain, virgin state). Prints element updates
per second for the explicit one-point kernel (f_int, hourglass control) and the implicit F-bar
kernel (f_int + K), and for reference the material kernel alone (update_points, one call per
point) so the element's own share can be read off.
Run: ``NUMBA_NUM_THREADS=1 python benchmarks/bench_internal_force.py``.
"""

import time

import numpy as np

from mpfem.element import OnePointState, QuadState, fbar_quad_kernel, onepoint_quad_kernel
from mpfem.element.shape import QUAD4_CENTRE_DERIVATIVES, QUAD4_GAUSS_DERIVATIVES
from mpfem.element.types import QUAD4
from mpfem.material.kernels import update_points
from mpfem.material.laws import LinearHardening
from mpfem.scene import paper_material

SIDE = 316
QUAD4_WEIGHTS = np.array(QUAD4.gauss_weights)
CENTRE_DILATATION = np.zeros((4, 0))  # F-bar j0 at the element centre (quad_fbar.dilatation_basis)
DT = 1e-6


def mesh():
    """Distorted structured mesh: nodes (n, 2), elements (m, 4)."""
    x, y = np.meshgrid(np.arange(SIDE + 1.0), np.arange(SIDE + 1.0))
    nodes = np.column_stack([x.ravel(), y.ravel()])
    interior = (nodes > 0).all(axis=1) & (nodes < SIDE).all(axis=1)
    rng = np.random.default_rng(0)
    nodes[interior] += 0.2 * rng.uniform(-1, 1, (int(interior.sum()), 2))
    index = np.arange(nodes.shape[0]).reshape(SIDE + 1, SIDE + 1)
    elements = np.column_stack(
        [
            index[:-1, :-1].ravel(),
            index[:-1, 1:].ravel(),
            index[1:, 1:].ravel(),
            index[1:, :-1].ravel(),
        ]
    )
    return nodes, elements


def best_time(function, repeats):
    """Smallest wall time of `repeats` calls (s)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def run_regime(name, law, gradient, pre_strain, ebar_n):
    """Time both kernels (and the bare material update) for one law and increment."""
    nodes_n, elements = mesh()
    m = elements.shape[0]
    params = np.tile(law.pack(), (m, 1))
    nodes = nodes_n @ gradient.T

    explicit = OnePointState.initial(m)
    explicit.elastic_left_cauchy_green[:] = pre_strain
    explicit.equivalent_plastic_strain[:] = ebar_n
    f_global = np.zeros(nodes.shape)
    out = OnePointState.initial(m)
    sigma = np.empty((m, 4))

    def run_explicit():
        f_global[:] = 0.0
        onepoint_quad_kernel(
            nodes,
            nodes_n,
            elements,
            params,
            explicit.elastic_left_cauchy_green,
            explicit.equivalent_plastic_strain,
            explicit.hourglass_force,
            explicit.hourglass_work,
            DT,
            0.05,
            f_global,
            sigma,
            out.elastic_left_cauchy_green,
            out.equivalent_plastic_strain,
            out.hourglass_force,
            out.hourglass_work,
        )

    implicit = QuadState.initial(m)
    implicit.elastic_left_cauchy_green[:] = pre_strain
    implicit.equivalent_plastic_strain[:] = ebar_n
    f_element = np.empty((m, 8))
    k_element = np.empty((m, 8, 8))
    sigma_gauss = np.empty((m, 4, 4))
    be = np.empty((m, 4, 4))
    ebar = np.empty((m, 4))

    def run_implicit():
        fbar_quad_kernel(
            nodes,
            nodes_n,
            elements,
            QUAD4_GAUSS_DERIVATIVES,
            QUAD4_CENTRE_DERIVATIVES,
            QUAD4_WEIGHTS,
            CENTRE_DILATATION,
            params,
            implicit.elastic_left_cauchy_green,
            implicit.equivalent_plastic_strain,
            DT,
            True,
            True,
            f_element,
            k_element,
            sigma_gauss,
            be,
            ebar,
        )

    f_points = np.tile(gradient, (m, 1, 1))
    unused = np.empty((0, 4, 4))

    def run_material():
        update_points(
            params[0],
            f_points,
            explicit.elastic_left_cauchy_green,
            explicit.equivalent_plastic_strain,
            DT,
            False,
            sigma,
            out.elastic_left_cauchy_green,
            out.equivalent_plastic_strain,
            unused,
        )

    for function in (run_explicit, run_implicit, run_material):
        function()
    t_material = best_time(run_material, 10)
    run_explicit()
    plastic = np.mean(out.equivalent_plastic_strain > ebar_n)
    t_explicit = best_time(run_explicit, 10)
    t_implicit = best_time(run_implicit, 5)
    print(
        f"{name}: {m} elements, plastic fraction {plastic:.3f} (explicit), "
        f"{np.mean(ebar > ebar_n):.3f} (implicit Gauss points)"
    )
    print(
        f"  explicit one-point quad, f_int + stress update : {m / t_explicit / 1e6:6.2f} "
        f"million element updates/s/core ({t_explicit * 1e3:.1f} ms per pass)"
    )
    print(
        f"  implicit F-bar quad, f_int + K + stress update : {m / t_implicit / 1e6:6.2f} "
        f"million element updates/s/core ({t_implicit * 1e3:.1f} ms per pass)"
    )
    print(
        f"  material update_points alone (1 point/element): {m / t_material / 1e6:6.2f} "
        f"million points/s"
    )


def main():
    copper = paper_material("cu-release-2d", "Cu").law
    linear = LinearHardening(
        youngs_modulus=128e3, poisson_ratio=0.33, yield_stress=300.0, hardening_modulus=1000.0
    )
    plastic_step = np.array([[1.0, 0.01], [0.0, 0.98]])
    elastic_step = np.array([[1.0, 1e-4], [0.0, 1.0 - 1e-4]])
    pre_strain = np.array([1.003, 0.996, 1.0, 0.001])
    virgin = np.array([1.0, 1.0, 1.0, 0.0])
    run_regime("power law, plastic", copper, plastic_step, pre_strain, 0.1)
    run_regime("linear hardening, plastic", linear, plastic_step, pre_strain, 0.1)
    run_regime("power law, elastic", copper, elastic_step, virgin, 0.0)


if __name__ == "__main__":
    main()
