"""Numba's parallel loops give the same numbers on one thread and on two.

The element loops run in chunks (:func:`mpfem.element.shape.element_chunks`) whose bounds do
not depend on the thread count: an F-bar element's force, tangent and state depend on that
element alone, and a one-point chunk holds whole bodies, so every node's force is summed by
one thread in element order. The results are therefore bitwise those of the one-thread
kernels, for any thread count, and a whole run's history is too. These tests need two numba
threads (NUMBA_NUM_THREADS >= 2) and are skipped on a one-core machine.
"""

import numba
import numpy as np
import pytest
from cu_material import cu_scene

import packings
from mpfem.compaction import build_model, run_compaction
from mpfem.element import OnePointState, QuadState, fbar_quad_forces, onepoint_quad_forces
from mpfem.element.shape import element_chunks
from mpfem.results import MemoryRecorder

needs_two = pytest.mark.skipif(
    numba.config.NUMBA_NUM_THREADS < 2, reason="one numba thread on this machine"
)


def _threads(count, call):
    """call() with ``count`` numba threads, then back to the caller's count."""
    before = numba.get_num_threads()
    numba.set_num_threads(count)
    try:
        return call()
    finally:
        numba.set_num_threads(before)


def _pressed_mesh():
    """The 2 x 2 Cu compact at fineness 12 (4 bodies, 4 x 108 elements) and a deformed state
    of it: nodes squeezed by 3% vertically with a small shear, random but fixed."""
    scene = cu_scene(
        "unused.json",
        mesh={"fineness": 12, "rotation": 0.0},
        loading={"target_density": 0.9, "punch_speed": 1.0},
    )
    model = build_model(scene, packings.tetragonal(n=4, diameter=2.0, material="Cu"))
    rng = np.random.default_rng(7)
    nodes_n = model.mesh.nodes
    nodes = nodes_n * [1.0, 0.97] + 1e-3 * rng.standard_normal(nodes_n.shape)
    return model, nodes, nodes_n


@needs_two
def test_fbar_elements_are_the_same_on_one_and_two_threads():
    """The F-bar Q4 force, tangent, stress and state on 2 threads equal those on 1 thread
    bitwise (np.array_equal: the per-element work is the same arithmetic)."""
    model, nodes, nodes_n = _pressed_mesh()
    m = model.mesh.n_elements
    state = QuadState.initial(m, 4)

    def forces():
        return fbar_quad_forces(nodes, nodes_n, model.mesh.elements, model.params, state, 1.0)

    one, two = _threads(1, forces), _threads(2, forces)
    assert len(element_chunks(m)) > 2  # the loop does run in several chunks
    for a, b in [
        (one.internal_force, two.internal_force),
        (one.stiffness, two.stiffness),
        (one.stress, two.stress),
        (one.state.elastic_left_cauchy_green, two.state.elastic_left_cauchy_green),
        (one.state.equivalent_plastic_strain, two.state.equivalent_plastic_strain),
    ]:
        assert np.array_equal(a, b)
    assert np.abs(one.stress).max() > 1.0  # the deformation does load the elements


@needs_two
def test_onepoint_elements_by_bodies_are_the_serial_loop():
    """The one-point Q4 loop in chunks of whole bodies on 2 threads gives bitwise the nodal
    forces and states of the single-chunk loop on one thread; a chunk boundary inside a body
    is not among the chunks element_chunks gives with the bodies' bounds."""
    model, nodes, nodes_n = _pressed_mesh()
    mesh = model.mesh
    chunks = element_chunks(mesh.n_elements, mesh.body_element_start)
    assert set(chunks.tolist()) <= set(mesh.body_element_start.tolist()) and len(chunks) > 2
    state = OnePointState.initial(mesh.n_elements)

    def forces(chunking):
        return onepoint_quad_forces(
            nodes, nodes_n, mesh.elements, model.params, state, 1e-6, 0.01, chunking
        )

    serial = _threads(1, lambda: forces(None))
    parallel = _threads(2, lambda: forces(chunks))
    assert np.array_equal(serial[0], parallel[0]) and np.array_equal(serial[1], parallel[1])
    for a, b in zip(serial[2].__dict__.values(), parallel[2].__dict__.values(), strict=True):
        assert np.array_equal(a, b)
    assert np.abs(serial[0]).max() > 0.0


@needs_two
@pytest.mark.parametrize("kind", ["implicit", "explicit"])
def test_runs_give_the_same_history_on_one_and_two_threads(kind):
    """A short run of the 2 x 2 compact (implicit: backward Euler, 6 increments; explicit:
    600 steps at 2000 mm/s, a row every 100) records the same history on 1 and 2 numba
    threads, every number bitwise but the wall time."""
    solver = {"kind": kind, "max_steps": 6 if kind == "implicit" else 600}
    speed = 1.0 if kind == "implicit" else 2000.0
    scene = cu_scene(
        "unused.json",
        mesh={"fineness": 8},
        loading={"target_density": 0.9, "punch_speed": speed},
        solver=solver,
        output={"record_every": 1, "fields_every": 10**6},
    )
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")

    def run():
        recorder = MemoryRecorder()
        run_compaction(scene, packing, recorder, progress=None)
        return recorder.rows

    one, two = _threads(1, run), _threads(2, run)
    assert len(one) == len(two) > 5 if kind == "implicit" else len(one) == len(two) > 3
    for a, b in zip(one, two, strict=True):
        assert {k: v for k, v in a.items() if k != "wall_time_s"} == {
            k: v for k, v in b.items() if k != "wall_time_s"
        }
