"""Mesh orientation and the rho-P curve of a tetragonal lattice ([mesh] rotation).

The structured disc mesh has a boundary node at 0, 90, 180 and 270 degrees, exactly where the
contacts of a square lattice sit, so with rotation 0 every contact starts vertex against vertex.
Node-to-segment contact then engages in jumps and the punch pressure rises in steps (found by
benchmarks/bench_speed_accuracy.py on the 4 x 4 compact: steps of up to 50% at densities that
move with the mesh, so P at a fixed density did not converge with the fineness). Turning every
mesh by a quarter of its node spacing puts each vertex opposite the middle of a facet.

Scene: the 2 x 2 tetragonal Cu compact of cu-packings-2d (E = 120 GPa, nu = 0.3, C = 448 MPa,
n = 0.126, mu = 0.2 particle-particle and particle-punch, smooth die wall), fineness 12, implicit
with increments of h0 / 400 = 0.01 mm, pressed to rho = 0.95 (about 5 s per run).
"""

import numpy as np
import pytest
from cu_material import cu_scene

import packings
from mpfem.compaction import run_compaction
from mpfem.results import MemoryRecorder
from mpfem.scene import Scene


def _scene(rotation: float) -> Scene:
    """The module docstring's scene, its meshes turned by ``rotation`` node spacings."""
    return cu_scene(
        "unused.json",
        contact={"friction": 0.2, "wall_friction": 0.0},
        mesh={"fineness": 12, "rotation": rotation},
        loading={"target_density": 0.95, "punch_speed": 1.0, "unload": False},
        solver={"kind": "implicit", "max_increment": 0.01},
        output={"record_every": 1, "fields_every": 100000},
    )


def _slope_ratio(rotation: float) -> float:
    """Largest over median dP/drho between increments at rho 0.80-0.95 (a step's signature)."""
    recorder = MemoryRecorder()
    packing = packings.tetragonal(n=4, diameter=2.0, material="Cu")
    run_compaction(_scene(rotation), packing, recorder, progress=None)
    rho = recorder.column("relative_density")
    pressure = recorder.column("punch_pressure_MPa")
    rows = np.flatnonzero((rho > 0.80) & (rho < 0.95))
    slope = (pressure[rows] - pressure[rows - 1]) / (rho[rows] - rho[rows - 1])
    return float(slope.max() / np.median(slope))


@pytest.fixture(scope="module")
def slope_ratios() -> dict[float, float]:
    return {rotation: _slope_ratio(rotation) for rotation in (0.0, 0.25)}


def test_vertex_to_vertex_contacts_make_pressure_steps(slope_ratios):
    """Rotation 0: somewhere the curve is more than 10 times as steep as its median slope (a
    step; measured 21.6). A smooth power-law hardening curve steepens by a few times over
    rho 0.80-0.95, not tenfold within one increment."""
    assert slope_ratios[0.0] > 10.0


def test_a_quarter_spacing_turn_removes_the_steps(slope_ratios):
    """Rotation 0.25: the steepest increment is less than 5 times the median slope (measured
    2.3), the steepening of a smooth curve; the bound lies between the two cases' values."""
    assert slope_ratios[0.25] < 5.0
