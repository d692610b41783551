"""Frictionless 4 x 4 square Cu lattice: the default solver against a quasi-static explicit run.

Run: ``PYTHONPATH=.:benchmarks python benchmarks/bench_frictionless_lattice.py [fineness] [seed]
[default|explicit] [--speed V] [--max-increment D] [--mass-scaling S] [--curve FILE.npz]``
(defaults 12, 0, default; V the punch speed in mm/s, 1 for the default solver and 500 for
explicit; D and S the default solver's ``[solver] max_increment`` in mm and ``mass_scaling``,
0 for its own h0 / 40 and automatic factor; FILE receives the loading curve,
relative_density and punch_pressure_MPa). ``seed`` 0 is the perfect lattice of
``packings.tetragonal`` (2 mm discs, each touching its neighbours); seed s > 0 shrinks every
radius by a random 0-1% (``numpy.random.default_rng(s)``), centres kept, so that no two discs
overlap: a perfect lattice has no packing seeds, and these imperfect ones give the spread that
issue 17's comparison is judged against. ``default``: implicit backward Euler with automatic
mass scaling (1.0e7 here: the inertia of the real mass at 3160 mm/s), smooth contact;
``explicit``: F-bar quads, real mass, history every 100 steps. Turned meshes (rotation 0.25),
friction 0, pressed to rho 0.97. Prints the wall time, the steps and P (top punch, MPa) at rho
0.85 / 0.90 / 0.95.

Measured (2026-12-25, this 2-core machine, one numba thread per run, two to four runs at
once), P at rho 0.85 / 0.90 / 0.95 in MPa:

| run | seed 1 | seed 2 | seed 3 |
|---|---|---|---|
| default | 253.78 / 339.09 / 500.37 | 254.06 / 331.86 / 493.50 | 253.43 / 340.29 / 497.88 |
| default D 0.004 | 248.59 / 338.45 / 503.87 | 252.74 / 344.23 / 498.46 | 254.69 / 332.40 / 501.21 |
| default D 0.002 | 249.15 / 341.72 / 501.02 | 250.42 / 338.47 / 500.37 | 245.71 / 336.63 / 497.28 |
| explicit, 2000 | 241.60 / 331.92 / 499.31 | 246.59 / 335.89 / 490.43 | 247.79 / 335.93 / 495.47 |
| explicit, 1000 | 256.84 / 336.71 / 496.35 | 252.66 / 343.10 / 506.54 | 254.63 / 351.07 / 508.05 |
| explicit, 500 | 255.42 / 338.65 / 506.76 | 251.93 / 349.15 / 504.28 | 252.17 / 345.40 / 506.48 |

(explicit at the punch speed in mm/s). Mean and spread (max - min) over the three seeds:

| run | mean | spread |
|---|---|---|
| default | 253.76 / 337.08 / 497.25 | 0.63 / 8.42 / 6.88 |
| default D 0.004 | 252.01 / 338.36 / 501.18 | 6.10 / 11.83 / 5.41 |
| default D 0.002 | 248.43 / 338.94 / 499.56 | 4.71 / 5.09 / 3.74 |
| explicit, 2000 | 245.33 / 334.58 / 495.07 | 6.19 / 4.01 / 8.88 |
| explicit, 1000 | 254.71 / 343.63 / 503.65 | 4.18 / 14.36 / 11.70 |
| explicit, 500 | 253.18 / 344.40 / 505.84 | 3.49 / 10.50 / 2.48 |

- Cost: default 158-281 increments in 83-122 s (D 0.004: 435-816 increments; D 0.002:
  868-1552); explicit at 500 mm/s 362,611-389,369 steps in 1461.6-1823.0 s, max kinetic /
  internal energy 1.36e-3 to 1.58e-3 (2.29e-3 to 4.36e-3 at 1000 mm/s, up to 1.22e-2 at 2000).
- The explicit reference converges with the speed: at 2000 mm/s it smears the jump of P from
  165 to 249 MPa between rho 0.830 and 0.840 (a stiffening of the imperfect lattices that the
  perfect one lacks; its mechanism is not examined) and sits 8.43 MPa (3.3%) below the
  default at 0.85; at 1000 and 500 mm/s its curve follows the default one through the jump.
- Explicit at 500 mm/s minus default: -0.58 / +7.32 / +8.59 MPa (-0.23 / +2.17 / +1.73%),
  within the default's seed spread at 0.85 and 0.90, above it at 0.95 (by 1.71 MPa; per seed
  +6.39 / +10.78 / +8.60). Against the default with D 0.004 it is +1.17 / +6.04 / +4.66,
  within that run's spread (6.10 / 11.83 / 5.41); against D 0.002 +4.75 / +5.46 / +6.28,
  outside its spread (4.71 / 5.09 / 3.74) at all three.
- The default solver's own increments move P by as much as the seeds do: on seed 1, D 0.004
  gives -5.19 / -0.64 / +3.50 MPa against the automatic increments. At 0.85 the three seeds
  sit on a plateau (P 250-258 between rho 0.845 and 0.865), which is why their spread there,
  0.63 MPa, is smaller than the increment effect.
- Why finer increments do not approach the explicit reference: backward Euler converges with
  the increment to the dynamics of the mass-scaled compact, and the automatic factor 1.0e7
  gives it the inertia of the real mass at 3160 mm/s, more than the explicit run at 2000 mm/s
  that is visibly not quasi-static. At the automatic increments backward Euler's numerical
  damping, which grows with the increment, presumably takes out much of that inertia (not
  separated here). With ``--mass-scaling 2.5e5`` (the real mass at 500 mm/s,
  as the explicit reference) and the automatic increments: 254.27 / 335.23 / 506.81,
  253.48 / 339.20 / 501.37, 250.47 / 341.96 / 502.47 (seeds 1-3, 287-308 increments); mean
  252.74 / 338.80 / 503.55, spread 3.80 / 6.73 / 5.44, explicit at 500 mm/s minus it
  +0.43 / +5.60 / +2.29, within the spread at all three densities. The same factor with
  D 0.002 on seed 1 (2178 increments): 250.27 / 349.80 / 504.22.
- perfect lattice: default 263.48 / 314.59 / 515.27 (69 increments); explicit at 2000 mm/s
  264.22 / 312.74 / 483.12 (85,215 steps). A 0.02 mm ``max_increment`` (111 increments) gives
  516.26 at 0.95. The perfect and the imperfect lattices take different paths as the
  frictionless lattice gives way (P at 0.90 differs by 17-26 MPa between them).
- Also on seed 1, with ``[solver] mass_scaling`` 1e2 / 1e4 instead of automatic: 252.00 /
  341.14 / 489.89 and 249.75 / 348.53 / 504.66 MPa (462 and 412 increments). The quasi-static
  path (``dynamics = "none"``) stalls on the imperfect lattice at 0.147 mm of punch travel.

Seeds 4-6, measured 2026-12-25 the same way (explicit at 500 mm/s: 389,224 / 369,464 /
392,393 steps in 2954.2 / 2933.0 / 2969.8 s, four to six runs on the 2 cores, max kinetic /
internal energy 2.11e-3 / 1.54e-3 / 8.73e-4; default 198 / 173 / 352 increments):

| run | seed 4 | seed 5 | seed 6 |
|---|---|---|---|
| default | 256.00 / 336.82 / 490.07 | 254.34 / 337.06 / 482.00 | 254.31 / 335.34 / 485.33 |
| explicit, 500 | 255.09 / 335.35 / 503.27 | 252.70 / 347.44 / 511.14 | 253.52 / 347.46 / 505.87 |

- Seeds 4-6 alone: explicit mean minus default mean -1.11 / +7.01 / +20.96 MPa against the
  default's spread 1.69 / 1.72 / 8.07: outside it at 0.90 and 0.95.
- All six seeds: default mean 254.32 / 336.74 / 491.53, explicit 253.47 / 343.91 / 506.30;
  explicit minus default per seed has mean -0.85 / +7.17 / +14.77 MPa and standard error
  0.54 / 3.02 / 3.50 (sample standard deviation / sqrt 6), so the gap at 0.95 (2.9%) is 4.2
  standard errors: a bias of the default, of which seeds 1-3's 1.7% was a low sample. The
  mean spread of the default's 20 seed triples is 1.47 / 5.36 / 13.29.
- At rho 0.95 every explicit seed lies at 503.3-511.1 MPa, every default one at 482.0-500.4;
  at 0.97 explicit 556.8-568.5, default 510.6-557.5. The default's compact gives way more
  near full density, as the mass-scaled explicit runs at 2000 mm/s did (490.4-499.3 at 0.95).
  With the reference's own inertia (``--mass-scaling 2.5e5``, seeds 1-3) the default path
  agreed (above); the automatic factor (1.0e7) is the one that biases P here.
- ``[solver] step_limit = 0.07`` does not change this: seeds 1-6 at 0.95 508.36 / 488.86 /
  494.97 / 487.10 / 494.98 / 491.04 (mean 494.22, explicit minus it +12.08).

The reference's inertia on all six seeds (``--mass-scaling 2.5e5``, about the automatic factor
of ``[solver] kinetic_estimate = 2.5e-5``; seeds 4-6 measured 2026-12-25, two or three runs at
once, 340 / 329 / 215 increments in 161.7 / 130.9 / 109.9 s):

| x2.5e5 | seed 4 | seed 5 | seed 6 |
|---|---|---|---|
| default | 247.53 / 346.45 / 500.60 | 247.38 / 349.28 / 503.47 | 252.30 / 342.78 / 509.27 |

- Seeds 4-6: mean 249.07 / 346.17 / 504.45, spread 4.92 / 6.50 / 8.68; explicit at 500 mm/s
  minus it +4.70 / -2.75 / +2.31, within the spread at all three densities, as on seeds 1-3
  (+0.44 / +5.60 / +2.29 against 3.80 / 6.74 / 5.44).
- All six: mean 250.90 / 342.48 / 504.00; explicit minus it per seed has mean +2.57 / +1.43 /
  +2.30 MPa, standard error 1.34 / 2.94 / 1.53 (0.45% at 0.95, 1.5 standard errors, against
  the automatic factor's 2.9% and 4.2). The 40-fold lighter inertia removes the bias; what it
  costs on the 65-disc packing is in bench_compaction_random65.
"""

from __future__ import annotations

import argparse
import dataclasses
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
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fineness", nargs="?", type=float, default=12.0)
    parser.add_argument("seed", nargs="?", type=int, default=0)
    parser.add_argument("solver", nargs="?", choices=("default", "explicit"), default="default")
    parser.add_argument("--speed", type=float, help="punch speed, mm/s (1 default, 500 explicit)")
    parser.add_argument("--max-increment", type=float, default=0.0, help="default solver, mm")
    parser.add_argument("--mass-scaling", type=float, default=0.0, help="default solver")
    parser.add_argument("--curve", help="write the loading curve (rho, P in MPa) to this .npz")
    args = parser.parse_args()
    if args.solver == "default":
        solver, speed, every = {"kind": "implicit"}, 1.0, 1
        if args.max_increment > 0.0:
            solver["max_increment"] = args.max_increment
            solver["initial_increment"] = min(args.max_increment, 0.02)
        solver["mass_scaling"] = args.mass_scaling
    else:
        solver, speed, every = {"kind": "explicit", "element": "fbar"}, 500.0, 100
    speed = args.speed or speed
    scene = cu_scene(
        args.fineness,
        {"target_density": 0.97, "punch_speed": speed},
        solver,
        {"record_every": every, "fields_every": 10**6},
        rotation=0.25,
        friction=0.0,
    )
    packing = lattice(args.seed)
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
        f"4 x 4 frictionless, fineness {args.fineness:g}, seed {args.seed}, {args.solver} at "
        f"{speed:g} mm/s: rho0 {rho[0]:.4f}, {summary['status']} in {wall:.1f} s, "
        f"{stats['steps']} steps, max KE / IE {stats['max_kinetic_to_internal']:.2e}"
    )
    print(f"P at rho {' / '.join(map(str, LEVELS))}: {at} MPa; warnings {summary['warnings']}")
    if args.curve:
        np.savez(args.curve, relative_density=rho, punch_pressure_MPa=pressure)
        print(f"the loading curve is in {args.curve}")


if __name__ == "__main__":
    main()
