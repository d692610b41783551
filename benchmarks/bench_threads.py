"""Speed-up of numba's parallel loops: the same run on 1 and on 2 threads, explicit and implicit.

Run: ``python benchmarks/bench_threads.py [fineness] [explicit steps] [implicit increments]``
(defaults 12, 3000, 12). The scene: the 65-disc random Cu packing of
bench_compaction_random65.py (seed 1, smooth contact, mu 0.2), pressed toward rho 0.97; the
explicit run at 2000 mm/s for the given steps, the implicit one (the default backward Euler)
for the given increments, each on 1 and then on 2 numba threads (``numba.set_num_threads``)
after a warm-up run that compiles the kernels. Prints each run's wall time, the speed-up 1 / 2
threads, and whether the two histories are equal number for number (they must be: the chunks
of the parallel loops do not depend on the thread count, tests/test_threads.py). Which loops
run in parallel: the element loops (F-bar Q4 / Q9 of the implicit solver, one-point Q4 of the
explicit one, in chunks of whole bodies); the contact kernels, the sparse assembly and
SuperLU stay on one thread (and the BLAS under SuperLU is held to one thread during a run,
mpfem.compaction.run._drive).

Measured 2026-12-25 on this 2-core machine, alone (``python -u benchmarks/bench_threads.py 12
3000 12``): explicit 3000 steps 11.04 s on 1 thread, 7.51 s on 2 (1.47x); implicit 12
increments 15.27 s and 13.71 s (1.11x: the SuperLU factorisations, half of an implicit
increment, run on one thread); the histories equal on both counts. Before the BLAS was held to
one thread: explicit 12.10 / 8.45 s, implicit 18.22 / 19.36 s (its threads and numba's competed
for the two cores).
"""

from __future__ import annotations

import sys
import time

import numba
import numpy as np
from cu_scene import cu_scene

from mpfem.compaction import run_compaction
from mpfem.results import MemoryRecorder
from packings.deposit import deposit
from packings.sizes import monodisperse


def _run(scene, packing, threads: int) -> tuple[float, list[dict]]:
    """(wall time s, history rows without their wall-time column) of a run on ``threads``."""
    numba.set_num_threads(threads)
    recorder = MemoryRecorder()
    start = time.perf_counter()
    run_compaction(scene, packing, recorder, progress=None)
    wall = time.perf_counter() - start
    rows = [{k: v for k, v in row.items() if k != "wall_time_s"} for row in recorder.rows]
    return wall, rows


def main() -> None:
    fineness = float(sys.argv[1]) if len(sys.argv) > 1 else 12.0
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 3000
    increments = int(sys.argv[3]) if len(sys.argv) > 3 else 12
    packing = deposit(monodisperse(65, 2.0), materials=np.full(65, "Cu"), seed=1)
    print(f"numba threads available: {numba.config.NUMBA_NUM_THREADS}")
    runs = (
        ("explicit", 2000.0, {"kind": "explicit", "max_steps": steps}, 100),
        ("implicit", 1.0, {"kind": "implicit", "max_steps": increments}, 1),
    )
    for kind, speed, solver, every in runs:
        scene = cu_scene(
            fineness,
            {"target_density": 0.97, "punch_speed": speed},
            solver,
            {"record_every": every, "fields_every": 10**6},
            contact={"surface": "smooth"},
        )
        _run(scene, packing, 1)  # compile
        one, rows_one = _run(scene, packing, 1)
        two, rows_two = _run(scene, packing, 2)
        print(
            f"{kind} ({solver['max_steps']} {'steps' if kind == 'explicit' else 'increments'}, "
            f"fineness {fineness:g}): 1 thread {one:.2f} s, 2 threads {two:.2f} s, speed-up "
            f"{one / two:.2f}; histories equal: {rows_one == rows_two}"
        )


if __name__ == "__main__":
    main()
