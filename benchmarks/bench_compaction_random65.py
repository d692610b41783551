"""The 65-disc random Cu packing of cu-packings-2d pressed to rho = 0.95 and released.

Run: ``python benchmarks/bench_compaction_random65.py [fineness] [kind] [speed] [options]
[contact] [target] [seed] [friction] [discs]`` (defaults 8, implicit, 1 mm/s, none, none, 0.95,
1, 0.2, 65: the deposition seed, the Coulomb coefficient between particles and on the punches
and the number of discs, deposited into the default die, about as tall as wide;
``options`` and
``contact`` are TOML for the [solver] and [contact] tables, lines separated by ";", e.g.
``'dynamics = "backward_euler";mass_scaling = 1e8' 'surface = "smooth"'``). The packing is
what ``mpfem pack random --n 65 --diameter 2 --seed 1 --material Cu`` builds: gravity deposition
of 65 discs of 2 mm (pymunk, CLI defaults: friction 0.5, smooth walls, restitution 0.3). Cu of
cu-packings-2d (E = 120 GPa, nu = 0.3, C = 448 MPa, n = 0.126, mu = 0.2 between particles and
against the punches, smooth die wall). Prints wall time (numba compilation included on a cold
cache), steps, iterations, cutbacks, final and peak density and pressure, the stabilisation
energy fraction, P at rho 0.80 / 0.85 / 0.90 / 0.95 and the warnings.

Measured (2 runs sharing the 2 cores; P in MPa at rho 0.80 / 0.85 / 0.90 / 0.95, smooth contact
``'surface = "smooth"'``, Quad4, rotation 0):

- fineness 8, to 0.95: the quasi-static path (default [solver]) stops at 0.110 mm of travel
  (rho 0.735; with faceted contact at 0.373 mm). Backward Euler, mass x1e6 / 1e7 / 1e8: 483.8 /
  314.1 / 189.9 s, 446 / 261 / 192 rows, P 81.64/182.65/271.10/419.36, 82.77/181.87/276.93/
  428.99, 82.44/178.21/269.65/421.94. Explicit at 2000 mm/s (stick / slip friction), 683.2 s:
  80.84/175.02/275.90/419.59.
- fineness 12, to 0.97 and released, backward Euler x1e8: 648.8 s, 235 increments, 2065
  iterations, 34 cutbacks, P 68.94/180.10/290.10/423.55, numerical dissipation 2.25% of the
  internal energy (warned). Automatic scaling (the default, mass_scaling = 0): 771.1 s
  (491.9 s alone), 298 increments, 2837 iterations, 39 cutbacks, P 80.15/184.90/295.88/429.45,
  numerical dissipation 0.75%. Explicit at 2000 mm/s: 2103.6 s, P 73.91/172.21/278.03/412.68.
  Seeds 2 and 3 (same scene, automatic scaling) gave 100.27/182.94/273.34/415.63 and
  138.54/212.32/300.51/448.32: the seeds' spread at 0.85 / 0.90 / 0.95 (29.4 / 27.2 / 32.7
  MPa) is larger than the explicit-implicit gap of seed 1 (12.7 / 17.9 / 16.8 MPa).
- Backward Euler with the smooth contact is the default since 2026-12-25, so ``'' ''`` runs it:
  fineness 12, to 0.97 and released, seed 1, mu 0.2: 469.5 s alone (the parallel element loops
  and SuperLU's ordering of regular tangents; the BLAS still threaded), the same 298 / 2837 /
  39 and pressures. mu 0 (``12 implicit 1 '' '' 0.97 1 0``): 449 increments, 3892 iterations,
  79 cutbacks, 1679.6 s beside other runs, P 60.58 / 136.91 / 230.90 / 386.08, numerical
  dissipation 1.33% of the internal energy (warned); explicit at 2000 mm/s (``12 explicit 2000
  '' 'surface = "smooth"' 0.97 1 0``): 1868.3 s, P 10.64 / 141.08 / 216.95 / 380.90, kinetic /
  internal energy up to 19 (warned: the frictionless discs flow at 2000 mm/s).
- 200 discs (``8 implicit 1 '' '' 0.97 1 0.2 200``, the default path, 2026-12-25, alone):
  rho0 0.7557, die 28.944 x 28.725 mm, 9600 elements; completed to 0.97 and released in
  1107.8 s, 612 increments, 6493 iterations, 37 cutbacks; P 14.92 / 111.76 / 212.39 / 380.08;
  numerical dissipation 1.17% of the internal energy (warned), friction 8.8% of the punch work.
- A 40-fold lighter inertia (``12 implicit 1 'mass_scaling = 3.2e5' '' 0.97 1 0.2``, 1/40 of
  the automatic 1.28e7; the factor the frictionless lattice needs, bench_frictionless_lattice):
  629 increments, 6105 iterations, 69 cutbacks, P 76.18 / 185.04 / 293.55 / 426.21, numerical
  dissipation 0.26% of the internal energy; 1552.0 s beside three to five other runs, 768.7 s
  alone (1.64 times the automatic factor's 469.5 s: 2.1 times the increments). With
  ``'mass_scaling = 3.2e5;step_limit = 0.07'`` beside it: 587 / 5865 / 60, P 75.01 / 184.96 /
  290.84 / 423.42, 1462.0 s (2026-12-25).
- What was tried to make that lighter inertia fit in 10 minutes (2026-12-25, the same command
  with the options named; none does):
  - ``easy_iterations`` 8 / 10 (more increments grow): 556 / 489 increments, 6236 / 5537
    iterations, 90 / 120 cutbacks, 1311.9 / 1344.3 s (the two side by side), P at 0.95
    417.65 / 429.79.
  - ``energy_tolerance = 1e-8;step_limit = 0.07`` (the residual alone decides, as it does
    about one iteration sooner in most increments): 588 / 5654 / 71, P 76.55 / 183.10 / 291.28
    / 419.79; 1153.9 s, alone for its first 803 s and not done by then (the run without these
    options took 768.7 s alone).
  - The last factorisation as GMRES preconditioner for the next tangents (refactoring when 6-20
    iterations do not reach 1e-6-1e-10): on the first 60 increments it replaced 87-177 of 712
    factorisations and took 104.6-111.9 s against 102.9 s; even below 1e-3 of the attempt's
    first residual it needed 6-10 iterations and failed in a third of the solves, as contact
    and plastic flow change the tangent at every iteration.
  - Pseudo-transient continuation (the Jacobian gets 39 x |r_k| / |r_0| times the inertia
    stiffness more, the residual the true inertia): 832 / 8456 / 41, 1388.0 s at one thread,
    P 80.04 / 182.52 / 283.30 / 417.53. On the frictionless lattice at mass x2.5e5: seed 4 359
    increments in 169.9 s against 340 in 161.7 s; seed 5 stalled in the release, the residual
    falling 3.4% an iteration (the added term shrinks only with the attempt's own first
    residual).
- With SuperLU's relax 1 / panel 2 (increment.REGULAR_ORDERING since 2026-12-25) and
  ``'kinetic_estimate = 2.5e-5'`` (the factor the lattice needs, 1/40 of the automatic one):
  606 increments, 6005 iterations, 62 cutbacks, P 77.02 / 181.26 / 288.69 / 421.43,
  numerical dissipation 0.27% of the internal energy; 849.6 s, alone for its first 661 s
  and not done by then: still above 10 minutes.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from cu_scene import cu_scene

from mpfem.compaction import run_compaction
from mpfem.results import MemoryRecorder
from packings.deposit import deposit
from packings.sizes import monodisperse

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def main() -> None:
    fineness = float(sys.argv[1]) if len(sys.argv) > 1 else 8.0
    kind = sys.argv[2] if len(sys.argv) > 2 else "implicit"
    speed = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0
    options = tomllib.loads(sys.argv[4].replace(";", "\n")) if len(sys.argv) > 4 else {}
    contact = tomllib.loads(sys.argv[5].replace(";", "\n")) if len(sys.argv) > 5 else {}
    target = float(sys.argv[6]) if len(sys.argv) > 6 else 0.95
    seed = int(sys.argv[7]) if len(sys.argv) > 7 else 1
    friction = float(sys.argv[8]) if len(sys.argv) > 8 else 0.2
    discs = int(sys.argv[9]) if len(sys.argv) > 9 else 65
    start = time.perf_counter()
    packing = deposit(monodisperse(discs, 2.0), materials=np.full(discs, "Cu"), seed=seed)
    packed = time.perf_counter() - start
    print(
        f"packing: {packing.n_particles} discs, rho0 {packing.relative_density():.4f}, die "
        f"{packing.die.width:.3f} x {packing.die.height:.3f} mm ({packed:.1f} s)"
    )
    recorder = MemoryRecorder()
    scene = cu_scene(
        fineness,
        {"target_density": target, "punch_speed": speed},
        {"kind": kind, **options},
        {"record_every": 1, "fields_every": 1000},
        contact=contact,
        friction=friction,
    )
    start = time.perf_counter()
    summary = run_compaction(scene, packing, recorder, progress=None)
    wall = time.perf_counter() - start
    stats = summary["statistics"]
    print(
        f"{kind} at {speed:g} mm/s [{options}], fineness {fineness:g}: "
        f"{summary['model']['elements']} elements, {summary['model']['nodes']} nodes"
    )
    print(
        f"status {summary['status']}, wall time {wall:.1f} s, steps {stats['steps']}, "
        f"iterations {stats['iterations']}, cutbacks {stats['cutbacks']}"
    )
    print(
        f"peak rho {summary['peak']['relative_density']:.4f} at "
        f"P {summary['peak']['punch_pressure_MPa']:.1f} MPa; final rho "
        f"{summary['final']['relative_density']:.4f}, max penetration "
        f"{stats['max_penetration']:.4f} of the element size"
    )
    print(
        f"numerical dissipation / internal energy "
        f"{summary['energies']['numerical_to_internal']:.2e}, max KE / IE "
        f"{stats['max_kinetic_to_internal']:.2e}, springback {summary['springback']['relative']}"
    )
    load = recorder.column("stage") == "load"
    density = recorder.column("relative_density")[load]
    pressure = recorder.column("punch_pressure_MPa")[load]
    at = [
        f"{np.interp(rho, density, pressure):.2f}" if rho <= density.max() else "not reached"
        for rho in (0.80, 0.85, 0.90, 0.95)
    ]
    print(f"P at rho 0.80 / 0.85 / 0.90 / 0.95: {' / '.join(at)} MPa")
    energies = summary["energies"]
    work = energies["external_work"]
    print(
        f"friction dissipation / punch work {energies['friction_dissipation'] / work:.4f}, "
        f"balance error / punch work {energies['balance_error'] / work:.2e}"
    )
    print("warnings:", summary["warnings"])


if __name__ == "__main__":
    main()
