"""Cost growth: wall time per step and peak memory against particle count and mesh.

Run: ``python benchmarks/bench_cost_growth.py [counts] [finenesses] [steps] [--implicit]``
(defaults ``16,64,256,1024 6,12 400``; with ``--implicit`` the steps are implicit increments of
h0 / 400, default 8, the element F-bar Q4 with the sparse direct solver). Each case presses a
square-lattice packing of N Cu discs (d = 2 mm, cu-packings-2d material, mu = 0.2, explicit
F-bar element, 2000 mm/s; or implicit) for a short
and a long run of ``steps / 4`` and ``steps`` steps (``max_steps``) in a fresh subprocess; the
time per step is the difference of the two wall times over the difference of the steps, so the
set-up (meshing, first stable step, numba loading) drops out. Peak memory is the subprocess's
maximum resident set size after the long run (it includes the interpreter and numba, about
0.2-0.3 GB, which the smallest case shows). Prints a table and the exponents b of the
least-squares fits time per step = a N^b (per fineness) and = a E^b over all cases (E the
element count). A case whose run fails is listed with its error and left out of the fits.

Measured with ``--implicit`` (2026-12-13, 2 cores shared with a study run; first 8 increments of
h0/400): 16 / 64 / 256 / 1024 discs at fineness 6 (528-33,792 elements): 0.0576 / 0.211 / 1.91 /
6.64 s per increment, 3.5-9.3 Newton iterations each, peak RSS 187-542 MB; 16 / 64 / 256 at
fineness 12 (1728-27,648 elements): 0.0769 / 0.838 / 1.19 s, 2.3-3.7 iterations, 199-511 MB.
Per increment ~ elements^1.07, per Newton iteration ~ elements^1.00 (0.016 s at 528 elements to
0.71 s at 33,792). 1024 discs at fineness 12 (110,592 elements, 221,184 DOFs) did not converge
in the first increment: the relative residual stayed at 1.0 through 20 iterations and every
cutback (about 10 min), so the sparse direct solve of the stabilised system gives no descent at
that size; it still fails so after the first increment started from a uniform compression
(which cured the same stall of the 20-disc HCP); not investigated further.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time

import numpy as np
from cu_scene import cu_scene


def one_case(n: int, fineness: float, steps: int, kind: str = "explicit") -> dict:
    """Run one case in this process; wall time (s), steps, elements, peak RSS (MB)."""
    import packings
    from mpfem.compaction import run_compaction
    from mpfem.results import MemoryRecorder

    packing = packings.tetragonal(n=n, diameter=2.0, material="Cu")
    if kind == "explicit":
        solver = {"kind": "explicit", "element": "fbar", "max_steps": steps}
    else:
        increment = float(packing.die.height) / 400.0
        solver = {
            "kind": "implicit",
            "max_steps": steps,
            "initial_increment": increment,
            "max_increment": increment,
        }
    scene = cu_scene(
        fineness,
        {"target_density": 0.95, "punch_speed": 2000.0, "unload": False},
        solver,
        {"record_every": 1000000, "fields_every": 1000000, "checkpoint_every": 1e9},
    )
    start = time.perf_counter()
    summary = run_compaction(scene, packing, MemoryRecorder(), progress=None)
    wall = time.perf_counter() - start
    peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # kB on Linux
    return {
        "wall_s": wall,
        "steps": summary["statistics"]["steps"],
        "iterations": summary["statistics"]["iterations"],
        "elements": summary["model"]["elements"],
        "peak_rss_MB": peak_kb / 1024.0,
    }


def measure(n: int, fineness: float, steps: int, kind: str = "explicit") -> dict:
    """Short and long runs in fresh subprocesses; the per-step time from their difference."""
    runs = []
    for count in (steps // 4, steps):
        out = subprocess.run(
            [sys.executable, __file__, "--one", str(n), str(fineness), str(count), kind],
            capture_output=True,
            text=True,
        )
        if out.returncode != 0:
            last = (out.stderr.strip().splitlines() or ["(no error output)"])[-1]
            return {"n": n, "fineness": fineness, "failed": last.split(";")[0]}
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    short, long = runs
    per_step = (long["wall_s"] - short["wall_s"]) / (long["steps"] - short["steps"])
    iterations = (long["iterations"] - short["iterations"]) / (long["steps"] - short["steps"])
    return {
        "n": n,
        "fineness": fineness,
        "per_step_s": per_step,
        "iterations_per_step": iterations,
        **long,
    }


def fit_exponent(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of log y against log x."""
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def main() -> None:
    if sys.argv[1:2] == ["--one"]:
        n, fineness, steps = int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
        print(json.dumps(one_case(n, fineness, steps, sys.argv[5])))
        return
    kind = "implicit" if "--implicit" in sys.argv else "explicit"
    args = [a for a in sys.argv[1:] if a != "--implicit"]
    counts = [int(v) for v in (args[0] if args else "16,64,256,1024").split(",")]
    finenesses = [float(v) for v in (args[1] if len(args) > 1 else "6,12").split(",")]
    steps = int(args[2]) if len(args) > 2 else (400 if kind == "explicit" else 8)
    if kind == "explicit":
        print("explicit F-bar, square lattice of Cu discs d = 2 mm, 2000 mm/s")
    else:
        print("implicit F-bar, sparse direct solve, square lattice of Cu discs d = 2 mm, h0 / 400")
    print("discs  fineness  elements  s per step  us per element-step  iters/step  peak RSS (MB)")
    rows = []
    for fineness in finenesses:
        for n in counts:
            row = measure(n, fineness, steps, kind)
            if "failed" in row:
                print(f"{n:5d}  {fineness:8g}  FAILED: {row['failed']}")
                continue
            rows.append(row)
            print(
                f"{n:5d}  {fineness:8g}  {row['elements']:8d}  {row['per_step_s']:10.3e}  "
                f"{1e6 * row['per_step_s'] / row['elements']:19.3f}  "
                f"{row['iterations_per_step']:10.2f}  {row['peak_rss_MB']:13.1f}"
            )
    for fineness in finenesses:
        mine = [r for r in rows if r["fineness"] == fineness]
        if len(mine) < 2:
            print(f"fineness {fineness:g}: fewer than two cases ran, no exponent")
            continue
        n = np.array([r["n"] for r in mine])
        b = fit_exponent(n, np.array([r["per_step_s"] for r in mine]))
        print(f"fineness {fineness:g}: time per step ~ N^{b:.3f}")
    if len(rows) < 2:
        return
    b = fit_exponent(
        np.array([r["elements"] for r in rows]), np.array([r["per_step_s"] for r in rows])
    )
    print(f"all cases: time per step ~ elements^{b:.3f}")
    if kind == "implicit":
        # the Newton iterations per increment differ from case to case; per iteration the cost
        # is that of one assembly and one sparse direct solve
        per_iteration = np.array([r["per_step_s"] / r["iterations_per_step"] for r in rows])
        b = fit_exponent(np.array([r["elements"] for r in rows]), per_iteration)
        print(f"all cases: time per Newton iteration ~ elements^{b:.3f}")


if __name__ == "__main__":
    main()
