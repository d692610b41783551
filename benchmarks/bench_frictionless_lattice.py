"""Frictionless 4 x 4 square Cu lattice: the default solver against a quasi-static explicit run.

Run: ``PYTHONPATH=.:benchmarks python benchmarks/bench_frictionless_lattice.py [fineness] [seed]
[solver]`` (defaults 12, 0, default). ``seed`` 0 is the perfect lattice of
``packings.tetragonal`` (2 mm discs, each touching its neighbours); seed s > 0 shrinks every
radius by a random 0-1% (``numpy.random.default_rng(s)``), centres kept, so that no two discs
overlap: a perfect lattice has no packing seeds, and these imperfect ones give the spread that
issue 17's comparison is judged against. ``solver``: "default" (implicit backward Euler with
automatic mass scaling, smooth contact, 1 mm/s) or "explicit" (F-bar quads, no mass scaling,
2000 mm/s, history every 100 steps). Turned meshes (rotation 0.25), friction 0, pressed to rho
0.97. Prints the wall time, the steps and P (top punch, MPa) at rho 0.85 / 0.90 / 0.95.

Measured (2026-12-25, this 2-core machine, one numba thread, partly beside another run),
P at 0.85 / 0.90 / 0.95 in MPa:

- perfect: default 263.48 / 314.59 / 515.27 (69 increments); explicit 264.22 / 312.74 /
  483.12 (85,215 steps); explicit - default +0.7 / -1.9 / -32.2;
- seed 1: default 253.78 / 339.09 / 500.37 (169 increments, 83.4 s); explicit 241.60 / 331.92 /
  499.31 (91,052 steps, 448.8 s); explicit - default -12.2 / -7.2 / -1.1;
- seed 2: default 254.06 / 331.86 / 493.50 (281 increments, 112.7 s); explicit 246.59 / 335.89 /
  490.43 (91,740 steps, 751.1 s beside other runs); explicit - default -7.5 / +4.0 / -3.1;
- seed 3: default 253.43 / 340.29 / 497.88 (158 increments, 106.0 s); explicit 247.79 / 335.93 /
  495.47 (90,483 steps, 739.0 s); explicit - default -5.6 / -4.4 / -2.4.

The spread of the three imperfect lattices on the default solver is 0.63 / 8.43 / 6.87 MPa. On
them the explicit mean is 8.4 / 2.5 / 2.2 MPa (3.3 / 0.7 / 0.4%) below the default one: within
the spread at 0.90 and 0.95, systematically below at 0.85 (by 5.6-12.2 MPa in each seed). The
explicit runs have kinetic / internal energy at most 0.3% (perfect) and 1.1% (seeds 2, 3).
The perfect lattice's gap at 0.95 (6.2%) does not come from the implicit run's increments (a 0.02 mm
``max_increment``, 111 increments, gives 516.26) nor from inertia. The perfect and the imperfect
lattices take different paths as the frictionless lattice gives way (P at 0.90 differs by 17-26
MPa between them). Nor is the 0.85 offset the default solver's inertia: on seed 1 with
``[solver] mass_scaling`` 1e2 / 1e4 instead of automatic, P at 0.85 / 0.90 / 0.95 is 252.00 /
341.14 / 489.89 and 249.75 / 348.53 / 504.66 MPa (462 and 412 increments). The quasi-static
path (``dynamics = "none"``) stalls on the imperfect lattice at 0.147 mm of punch travel.
"""

from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np
from cu_scene import cu_scene

import packings
from mpfem.compaction import run_compaction
from mpfem.results import MemoryRecorder

LEVELS = (0.85, 0.90, 0.95)
SHRINK = 0.01  # largest relative radius reduction of an imperfect lattice


def lattice(seed: int) -> packings.Packing:
    """The 16-disc square lattice, perfect (seed 0) or with radii shrunk by up to 1%."""
    packing = packings.tetragonal(n=16, diameter=2.0, material="Cu")
    if seed == 0:
        return packing
    rng = np.random.default_rng(seed)
    shrink = 1.0 - SHRINK * rng.random(packing.radii.size)
    return dataclasses.replace(packing, radii=packing.radii * shrink)


def main() -> None:
    fineness = float(sys.argv[1]) if len(sys.argv) > 1 else 12.0
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
    kind = sys.argv[3] if len(sys.argv) > 3 else "default"
    if kind == "default":
        solver, speed, every = {"kind": "implicit"}, 1.0, 1
    elif kind == "explicit":
        solver, speed, every = {"kind": "explicit", "element": "fbar"}, 2000.0, 100
    else:
        raise SystemExit(f"solver is 'default' or 'explicit', got {kind!r}")
    scene = cu_scene(
        fineness,
        {"target_density": 0.97, "punch_speed": speed},
        solver,
        {"record_every": every, "fields_every": 10**6},
        rotation=0.25,
        friction=0.0,
    )
    packing = lattice(seed)
    recorder = MemoryRecorder()
    start = time.perf_counter()
    summary = run_compaction(scene, packing, recorder, progress=None)
    wall = time.perf_counter() - start
    load = recorder.column("stage") == "load"
    rho = recorder.column("relative_density")[load]
    pressure = recorder.column("punch_pressure_MPa")[load]
    stats = summary["statistics"]
    at = " / ".join(f"{np.interp(level, rho, pressure):.2f}" for level in LEVELS)
    print(
        f"4 x 4 frictionless, fineness {fineness:g}, seed {seed}, {kind}: rho0 {rho[0]:.4f}, "
        f"{summary['status']} in {wall:.1f} s, {stats['steps']} steps, max KE / IE "
        f"{stats['max_kinetic_to_internal']:.2e}"
    )
    print(f"P at rho {' / '.join(map(str, LEVELS))}: {at} MPa; warnings {summary['warnings']}")


if __name__ == "__main__":
    main()
