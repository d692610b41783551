"""The ti64-hvc-2d3d packing of the paper's size (174 discs) pressed on the default solver path.

Run: ``python benchmarks/bench_ti64_default_path.py [fineness] [friction] [solver] [size]``
(defaults 8, 0.1, '', full; ``solver``: TOML for the [solver] table, lines separated by ";",
e.g. ``'kind = "explicit";element = "fbar";target_time_step = 2e-8'`` for the study's explicit
solver, ``'mass_scaling = 1'`` for the default path with the real inertia; ``size``: "full" or
"quick", the study's quick packing of 40 discs in a die 1.0 mm wide, for mesh convergence).
The packing and the loading are those of ``studies/ti64_hvc_2d/compute.py`` at its
full size: 174 Gaussian-sized Ti-6Al-4V discs (D10/D50/D90 = 102/152/226 um, seed 1) deposited
into a die 2.0 mm wide, the top punch following the paper's linear displacement-time curve to a
true strain of 0.2423 in 2.0 ms (262 mm/s), Johnson-Cook Ti64 (strain-rate term included), smooth
die walls. With no ``solver`` the scene's [solver] table is empty, so the run takes the scene
defaults: implicit, backward-Euler dynamics with automatic mass scaling, smooth contact.

Prints the wall time (numba compilation included on a cold cache), increments, iterations,
cutbacks, the final density, the pressures (bottom punch, MPa) at the study's density levels,
the energies and the warnings.

Measured (2026-12-25, this 2-core machine shared with one or two other runs): fineness 8
(8352 elements, 9918 nodes), mu 0.1, the default path: completed the paper's strain in 932.3 s,
333 increments, 3359 Newton iterations, 30 cutbacks, automatic mass scaling x1515; rho0 0.7700
(meshed), final rho 0.9811 at 2087.51 MPa; P at rho 0.80 / 0.85 / 0.90 / 0.95 / 0.97 =
162.53 / 513.84 / 918.45 / 1502.14 / 1850.07 MPa; friction dissipation 7.65% of the punch work,
balance error -2.1e-12 of it, numerical dissipation 0.53% of the internal energy, no warnings
(kinetic / internal energy up to 2.2 while the first contacts form). The study's explicit
solver (``8 0.1 'kind = "explicit";element = "fbar";target_time_step = 5.5e-8'``, added mass
x4790, alone): 538.1 s, 40,560 steps, P 162.06 / 581.70 / 920.84 / 1451.80 / 1817.87 MPa at the
same densities, final 2072.34 MPa at rho 0.9811; warned kinetic / internal energy 1.56 at step
3700.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace

import numpy as np

from mpfem.compaction import run_compaction
from mpfem.results import MemoryRecorder
from mpfem.scene import ContactSpec, OutputSpec, SolverSpec, parse_options
from studies.ti64_hvc_2d.compute import FULL, LEVELS, QUICK, build_packing, scene_for

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def main() -> None:
    fineness = float(sys.argv[1]) if len(sys.argv) > 1 else 8.0
    friction = float(sys.argv[2]) if len(sys.argv) > 2 else 0.1
    table = tomllib.loads(sys.argv[3].replace(";", "\n")) if len(sys.argv) > 3 else {}
    sizes = {"full": FULL, "quick": QUICK}
    size = replace(sizes[sys.argv[4] if len(sys.argv) > 4 else "full"], fineness=fineness)
    packing = build_packing(size.discs, size.width, size.seed)
    print(
        f"packing: {packing.n_particles} discs, rho0 {packing.relative_density():.4f}, die "
        f"{packing.die.width:.3f} x {packing.die.height:.3f} mm"
    )
    scene = scene_for(size, friction, packing.die.height)
    kind = table.pop("kind", "implicit")
    solver = SolverSpec(kind=kind, options=parse_options(kind, table))
    scene = replace(
        scene,
        solver=solver,
        contact=replace(scene.contact, surface=ContactSpec().surface),
        output=OutputSpec(record_every=1, fields_every=100000),
    )
    recorder = MemoryRecorder()
    start = time.perf_counter()
    summary = run_compaction(scene, packing, recorder, progress=print)
    wall = time.perf_counter() - start
    stats = summary["statistics"]
    print(
        f"{scene.solver.kind} [{table}], fineness {fineness:g}, mu {friction:g}: "
        f"{summary['model']['elements']} elements, {summary['model']['nodes']} nodes"
    )
    print(
        f"status {summary['status']}, wall time {wall:.1f} s, steps {stats['steps']}, "
        f"iterations {stats.get('iterations')}, cutbacks {stats.get('cutbacks')}, "
        f"added mass {stats.get('added_mass_fraction')}, mass scaling {stats.get('mass_scaling')}"
    )
    load = recorder.column("stage") == "load"
    density = recorder.column("relative_density")[load]
    pressure = recorder.column("bottom_pressure_MPa")[load]
    at = [
        f"{np.interp(rho, density, pressure):.2f}" if density[0] <= rho <= density.max() else "-"
        for rho in LEVELS
    ]
    print(f"rho0 {density[0]:.4f}, final rho {density[-1]:.4f}, P {pressure[-1]:.2f} MPa")
    print(f"P at rho {' / '.join(map(str, LEVELS))}: {' / '.join(at)} MPa")
    energies = summary["energies"]
    work = energies["external_work"]
    print(
        f"friction dissipation / punch work {energies['friction_dissipation'] / work:.4f}, "
        f"balance error / punch work {energies['balance_error'] / work:.2e}, numerical / "
        f"internal {energies.get('numerical_to_internal')}, max KE / IE "
        f"{stats['max_kinetic_to_internal']:.2e}"
    )
    print("warnings:", summary["warnings"])


if __name__ == "__main__":
    main()
