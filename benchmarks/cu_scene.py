"""The benchmarks' scene: Cu discs of cu-packings-2d in a smooth die (shared by the scripts).

The material is ``paper_material("cu-packings-2d", "Cu")`` (mpfem/data/materials.toml: E = 120
GPa, nu = 0.3, C = 448 MPa, n = 0.126, 8.96 g/cm^3); mu = 0.2 between particles and against
the punches, smooth die wall. The scripts give the mesh fineness and the [loading], [solver]
and [output] tables as dicts of their scene keys (:func:`mpfem.scene.build_scene`); the packing
is passed to the solver directly, so the packing file is never read.
"""

from __future__ import annotations

import time
from typing import Any

import packings
from mpfem.compaction import CompactionError, run_compaction
from mpfem.results import MemoryRecorder
from mpfem.scene import Scene, build_scene, paper_material

COPPER = paper_material("cu-packings-2d", "Cu")
# few history rows, no field snapshots: what most benchmarks need
QUIET_OUTPUT = {"record_every": 1, "fields_every": 100000}


def cu_scene(
    fineness: float,
    loading: dict[str, Any],
    solver: dict[str, Any],
    output: dict[str, Any] | None = None,
    rotation: float = 0.0,
    contact: dict[str, Any] | None = None,
    friction: float = 0.2,
    kind: str = "structured",
    order: int = 1,
) -> Scene:
    """The scene at mesh ``fineness`` (diameter / element size) and mesh ``rotation``
    (fraction of the boundary node spacing) with these tables (dicts of scene keys; ``output``
    None: :data:`QUIET_OUTPUT`); ``contact``: more keys of the [contact] table
    (penalty_factor, slip_velocity, ...); ``friction``: the Coulomb coefficient between
    particles and on the punches; ``kind``: the [mesh] kind ("structured" or "gmsh"); ``order``:
    the [mesh] element order (1 Quad4, 2 Quad9)."""
    return build_scene(
        "unused.json",
        {"Cu": COPPER},
        contact={"friction": friction, "wall_friction": 0.0, **(contact or {})},
        mesh={"fineness": fineness, "rotation": rotation, "kind": kind, "order": order},
        loading=loading,
        solver=solver,
        output=QUIET_OUTPUT if output is None else output,
    )


def timed_run(scene: Scene, packing: packings.Packing) -> tuple[MemoryRecorder, dict, float]:
    """Run ``scene`` on ``packing`` without progress output; returns (recorder, summary, wall
    time s), or (None, {"failed": first clause of the error}, wall time s) when the solver
    stops with a CompactionError."""
    recorder = MemoryRecorder()
    start = time.perf_counter()
    try:
        summary = run_compaction(scene, packing, recorder, progress=None)
    except CompactionError as error:
        return None, {"failed": str(error).split(";")[0]}, time.perf_counter() - start
    return recorder, summary, time.perf_counter() - start
