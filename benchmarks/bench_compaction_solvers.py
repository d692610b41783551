"""Implicit vs explicit punch pressure of the 4 x 4 tetragonal Cu compact at rho = 0.85, 0.90, 0.95.

Run: ``python benchmarks/bench_compaction_solvers.py [fineness] [explicit speed mm/s]``
(defaults 8 and 2000). Both solvers press the 16-disc tetragonal packing of cu-packings-2d
(E = 120 GPa, nu = 0.3, C = 448 MPa, n = 0.126, mu = 0.2 particle-particle and particle-punch,
smooth die wall, 8.96 g/cm^3) to rho = 0.96 without release; the implicit run with increments of
at most h0 / 400, the explicit one at the given punch speed without mass scaling. Prints the
three pressures per solver, their relative difference, wall times and the explicit run's
largest kinetic / internal energy ratio and hourglass energy fraction.
"""

from __future__ import annotations

import sys
import time

import numpy as np

import packings
from mpfem.compaction import run_compaction
from mpfem.results import MemoryRecorder
from mpfem.scene import parse_scene

SCENE = """
[packing]
file = "unused.json"
[materials.Cu]
law = "power"
E = 120000.0
nu = 0.3
C = 448.0
n = 0.126
density = 8.96
[contact]
friction = 0.2
wall_friction = 0.0
[mesh]
fineness = {fineness}
[loading]
target_density = 0.96
punch_speed = {speed}
unload = false
[solver]
kind = "{kind}"
{options}
[output]
record_every = 1
fields_every = 100000
"""
DENSITIES = (0.85, 0.90, 0.95)


def pressures(kind: str, fineness: float, speed: float, options: str):
    """Punch pressures at DENSITIES (MPa, interpolated), the summary and the wall time (s)."""
    packing = packings.tetragonal(n=16, diameter=2.0, material="Cu")
    scene = parse_scene(SCENE.format(fineness=fineness, speed=speed, kind=kind, options=options))
    recorder = MemoryRecorder()
    start = time.perf_counter()
    summary = run_compaction(scene, packing, recorder, progress=None)
    wall = time.perf_counter() - start
    rho = recorder.column("relative_density")
    pressure = recorder.column("punch_pressure_MPa")
    return np.interp(DENSITIES, rho, pressure), summary, wall


def main() -> None:
    fineness = float(sys.argv[1]) if len(sys.argv) > 1 else 8.0
    speed = float(sys.argv[2]) if len(sys.argv) > 2 else 2000.0
    implicit, _, implicit_wall = pressures("implicit", fineness, 1.0, "max_increment = 0.02")
    explicit, summary, explicit_wall = pressures("explicit", fineness, speed, "")
    print(f"4 x 4 tetragonal Cu, fineness {fineness:g}, explicit punch speed {speed:g} mm/s")
    print("rho    implicit P (MPa)  explicit P (MPa)  (explicit - implicit) / implicit")
    for rho, p_i, p_e in zip(DENSITIES, implicit, explicit, strict=True):
        print(f"{rho:.2f}   {p_i:14.2f}  {p_e:16.2f}  {(p_e - p_i) / p_i:+.4f}")
    stats, energies = summary["statistics"], summary["energies"]
    print(
        f"wall time: implicit {implicit_wall:.1f} s, explicit {explicit_wall:.1f} s "
        f"({stats['steps']} steps of {stats['time_step_s']:.3e} s)"
    )
    print(
        f"explicit max KE / IE {stats['max_kinetic_to_internal']:.2e}, hourglass / IE "
        f"{energies['hourglass_to_internal']:.2e}"
    )


if __name__ == "__main__":
    main()
