"""Does the default implicit solver converge on every mesh the defaults produce?

Run: ``PYTHONPATH=.:benchmarks python benchmarks/bench_default_meshes.py [FINENESS ...]
[--order 1|2] [--rotation R]`` (default finenesses 6 8 10 12 16 20 24 32, order 1, the mesh's
default rotation: 0 below fineness 12, 0.25 from 12 on, :class:`mpfem.scene.MeshSpec`).

The 16-disc tetragonal Cu compact of examples/cu_tetragonal16.toml (benchmarks/cu_scene.py:
cu-packings-2d copper, mu = 0.2 between particles and on the punches, smooth die wall, smooth
contact), pressed to rho = 0.95 at 1 mm/s and released, with every [solver] key at its default
(backward Euler, automatic mass scaling, increments from h0 / 400 up to h0 / 40). Printed per
fineness: the mesh, whether the run completed, the wall time, increments, Newton iterations,
cutbacks, the final (released) density, P (MPa) at rho 0.80 / 0.85 / 0.90 / 0.95 and the
run's warnings. A run that fails prints the solver's message instead.

Measured 2026-12-25 (2 shared cores, beside three to five other runs; Quad4, the default
rotation; wall times therefore only roughly comparable):

| fineness | rotation | done | wall s | incr. | iter. | cutbacks | P at 0.80 / 0.85 / 0.90 / 0.95 |
|---|---|---|---|---|---|---|---|
| 6 | 0 | yes | 2.9 | 19 | 89 | 0 | 130.27 / 244.27 / 282.41 / 313.47 |
| 8 | 0 | yes | 5.5 | 20 | 109 | 0 | 103.79 / 249.87 / 333.67 / 406.44 |
| 10 | 0 | yes | 8.2 | 20 | 110 | 0 | 123.90 / 179.61 / 348.36 / 466.81 |
| 12 | 0.25 | yes | 28.1 | 37 | 299 | 6 | 103.44 / 222.18 / 338.49 / 482.72 |
| 16 | 0.25 | yes | 47.7 | 37 | 330 | 5 | 113.11 / 238.37 / 348.57 / 492.56 |
| 20 | 0.25 | yes | 93.0 | 42 | 398 | 5 | 113.63 / 239.84 / 352.88 / 505.07 |
| 24 | 0.25 | yes | 224.4 | 47 | 433 | 4 | 114.26 / 241.78 / 361.57 / 510.53 |
| 32 | 0.25 | yes | 366.4 | 65 | 568 | 8 | 116.82 / 245.51 / 362.74 / 517.88 |

With ``--rotation 0.25`` the coarse meshes, on which the quasi-static path used to stall (the
reason for MeshSpec's rotation rule), completed too: fineness 6 / 8 / 10 in 29 / 31 / 34
increments, 233 / 245 / 288 iterations, 1 / 3 / 4 cutbacks, P 134.88 / 212.72 / 317.44 /
467.77, 115.02 / 226.12 / 320.98 / 462.09 and 101.72 / 229.00 / 330.19 / 477.10. The unturned
coarse meshes' P(rho) steps (fineness 6 reaches only 313 MPa at 0.95): that is issue 16's
vertex contact, not a convergence failure. Every run ended at rho 0.9443-0.9450 after release.

Quad9 (``--order 2``, ``6 8 10 12 16``, the same day and machine, beside three other runs):

| fineness | rotation | done | wall s | incr. | iter. | cutbacks | P at 0.80 / 0.85 / 0.90 / 0.95 |
|---|---|---|---|---|---|---|---|
| 6 | 0 | yes | 14.1 | 26 | 186 | 3 | 105.92 / 221.61 / 360.19 / 494.38 |
| 8 | 0 | yes | 26.3 | 29 | 214 | 4 | 118.95 / 258.13 / 353.30 / 515.78 |
| 10 | 0 | yes | 58.7 | 33 | 241 | 6 | 122.62 / 243.98 / 364.98 / 515.87 |
| 12 | 0.25 | yes | 184.9 | 54 | 519 | 5 | 121.20 / 244.03 / 370.88 / 514.21 |
| 16 | 0.25 | yes | 455.1 | 69 | 650 | 8 | 116.63 / 248.21 / 365.07 / 519.74 |

Quad9 at 20 to 32 was not run (the 16 took 455.1 s here).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from cu_scene import COPPER, QUIET_OUTPUT

import packings
from mpfem.compaction import CompactionError, run_compaction
from mpfem.results import MemoryRecorder
from mpfem.scene import build_scene

FINENESSES = (6.0, 8.0, 10.0, 12.0, 16.0, 20.0, 24.0, 32.0)
LEVELS = (0.80, 0.85, 0.90, 0.95)


def run(fineness: float, order: int, rotation: float | None) -> str:
    """One default-solver run of the 16-disc compact at this mesh; its printed line."""
    mesh = {"fineness": fineness, "order": order}
    if rotation is not None:
        mesh["rotation"] = rotation
    scene = build_scene(
        "unused.json",
        {"Cu": COPPER},
        contact={"friction": 0.2, "wall_friction": 0.0},
        mesh=mesh,
        loading={"target_density": 0.95, "punch_speed": 1.0},
        solver={"kind": "implicit"},
        output=QUIET_OUTPUT,
    )
    packing = packings.tetragonal(n=16, diameter=2.0, material="Cu")
    recorder = MemoryRecorder()
    start = time.perf_counter()
    try:
        summary = run_compaction(scene, packing, recorder, progress=None)
    except CompactionError as error:
        return f"{scene.mesh}: FAILED after {time.perf_counter() - start:.1f} s: {error}"
    wall = time.perf_counter() - start
    load = recorder.column("stage") == "load"
    rho = recorder.column("relative_density")[load]
    pressure = recorder.column("punch_pressure_MPa")[load]
    at = " / ".join(f"{np.interp(level, rho, pressure):.2f}" for level in LEVELS)
    stats = summary["statistics"]
    return (
        f"{scene.mesh}: {summary['status']} in {wall:.1f} s, {stats['steps']} increments, "
        f"{stats['iterations']} iterations, {stats['cutbacks']} cutbacks, final rho "
        f"{summary['final']['relative_density']:.4f}; P at rho 0.80 / 0.85 / 0.90 / 0.95: {at} "
        f"MPa; warnings {summary['warnings']}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fineness", type=float, nargs="*", default=list(FINENESSES))
    parser.add_argument("--order", type=int, default=1, choices=(1, 2))
    parser.add_argument("--rotation", type=float, default=None, help="default: the mesh's")
    args = parser.parse_args()
    for fineness in args.fineness:
        print(run(fineness, args.order, args.rotation), flush=True)


if __name__ == "__main__":
    main()
