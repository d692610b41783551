"""Cost growth: explicit wall time per step and peak memory against particle count and mesh.

Run: ``python benchmarks/bench_cost_growth.py [counts] [finenesses] [steps]``
(defaults ``16,64,256,1024 6,12 400``). Each case presses a square-lattice packing of N Cu discs
(d = 2 mm, cu-packings-2d material, mu = 0.2, explicit F-bar element, 2000 mm/s) for a short
and a long run of ``steps / 4`` and ``steps`` steps (``max_steps``) in a fresh subprocess; the
time per step is the difference of the two wall times over the difference of the steps, so the
set-up (meshing, first stable step, numba loading) drops out. Peak memory is the subprocess's
maximum resident set size after the long run (it includes the interpreter and numba, about
0.2-0.3 GB, which the smallest case shows). Prints a table and the exponents b of the
least-squares fits time per step = a N^b (per fineness) and = a E^b over all cases (E the
element count).
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time

import numpy as np
from cu_scene import cu_scene


def one_case(n: int, fineness: float, steps: int) -> dict:
    """Run one case in this process; wall time (s), steps, elements, peak RSS (MB)."""
    import packings
    from mpfem.compaction import run_compaction
    from mpfem.results import MemoryRecorder

    packing = packings.tetragonal(n=n, diameter=2.0, material="Cu")
    scene = cu_scene(
        fineness,
        "target_density = 0.95\npunch_speed = 2000.0\nunload = false",
        f'kind = "explicit"\nelement = "fbar"\nmax_steps = {steps}',
        "record_every = 1000000\nfields_every = 1000000\ncheckpoint_every = 1e9",
    )
    start = time.perf_counter()
    summary = run_compaction(scene, packing, MemoryRecorder(), progress=None)
    wall = time.perf_counter() - start
    peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # kB on Linux
    return {
        "wall_s": wall,
        "steps": summary["statistics"]["steps"],
        "elements": summary["model"]["elements"],
        "peak_rss_MB": peak_kb / 1024.0,
    }


def measure(n: int, fineness: float, steps: int) -> dict:
    """Short and long runs in fresh subprocesses; the per-step time from their difference."""
    runs = []
    for count in (steps // 4, steps):
        out = subprocess.run(
            [sys.executable, __file__, "--one", str(n), str(fineness), str(count)],
            capture_output=True,
            text=True,
            check=True,
        )
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    short, long = runs
    per_step = (long["wall_s"] - short["wall_s"]) / (long["steps"] - short["steps"])
    return {"n": n, "fineness": fineness, "per_step_s": per_step, **long}


def fit_exponent(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of log y against log x."""
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def main() -> None:
    if sys.argv[1:2] == ["--one"]:
        n, fineness, steps = int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
        print(json.dumps(one_case(n, fineness, steps)))
        return
    counts = [int(v) for v in (sys.argv[1] if len(sys.argv) > 1 else "16,64,256,1024").split(",")]
    finenesses = [float(v) for v in (sys.argv[2] if len(sys.argv) > 2 else "6,12").split(",")]
    steps = int(sys.argv[3]) if len(sys.argv) > 3 else 400
    print("explicit F-bar, square lattice of Cu discs d = 2 mm, 2000 mm/s")
    print("discs  fineness  elements  s per step  us per element-step  peak RSS (MB)")
    rows = []
    for fineness in finenesses:
        for n in counts:
            row = measure(n, fineness, steps)
            rows.append(row)
            print(
                f"{n:5d}  {fineness:8g}  {row['elements']:8d}  {row['per_step_s']:10.3e}  "
                f"{1e6 * row['per_step_s'] / row['elements']:19.3f}  {row['peak_rss_MB']:13.1f}"
            )
    for fineness in finenesses:
        mine = [r for r in rows if r["fineness"] == fineness]
        n = np.array([r["n"] for r in mine])
        b = fit_exponent(n, np.array([r["per_step_s"] for r in mine]))
        print(f"fineness {fineness:g}: time per step ~ N^{b:.3f}")
    b = fit_exponent(
        np.array([r["elements"] for r in rows]), np.array([r["per_step_s"] for r in rows])
    )
    print(f"all cases: time per step ~ elements^{b:.3f}")


if __name__ == "__main__":
    main()
