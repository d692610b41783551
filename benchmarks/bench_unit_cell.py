"""Unit cell vs the whole 4 x 4 tetragonal Cu compact: punch pressure and cost.

Run: ``python benchmarks/bench_unit_cell.py [fineness] [increments]`` (defaults ``10 400``).
Three implicit runs press discs of d = 2 mm with the material of cu-packings-2d (E = 120 GPa,
nu = 0.3, C = 448 MPa, n = 0.126, 8.96 g/cm^3) and a smooth die wall to rho = 0.95, without
release:

(a) the 16-disc 4 x 4 lattice with mu = 0.2 particle-particle and particle-punch (the paper's);
(b) the same lattice with mu = 0 everywhere;
(c) its unit cell (:func:`packings.unit_cell`: one disc in a 2 x 2 mm die), mu = 0 everywhere:
    its walls and punches stand for mirror planes, which carry no shear.

The meshes are not turned (``[mesh] rotation = 0``): a turned disc mesh is not mirror-symmetric, so
the compact would no longer be a mirror repetition of the cell. Every run takes punch increments of
its own initial height / ``increments`` (fixed: initial and largest increment equal), so the three
see the same nominal strain increments and the same recorded densities. Printed: P (MPa,
interpolated in the history) at rho = 0.80, 0.85, 0.90, 0.95 for each run, the relative differences
(c - a) / a and (c - b) / b, the wall time and increments of each run (after an untimed warm-up run
of the cell, so numba loading is not counted) and the cost ratios a / c and b / c.

Running the unit cell of a scene yourself: write its packing with ``mpfem pack tetragonal --n 1
--diameter 2 --material Cu -o cell.json`` (or ``packings.save(packings.unit_cell(packing),
"cell.json")``), copy the scene (e.g. ``examples/cu_tetragonal16.toml``), point ``[packing] file``
at ``cell.json``, set ``[contact] friction = 0.0`` and ``wall_friction = 0.0`` and ``[mesh]
rotation = 0``, and scale the length options of ``[solver]`` by the cell's height over the
compact's (``max_increment = 0.2`` for the 8 mm compact becomes ``0.05`` for the 2 mm cell); then
``mpfem run`` as usual. Its history's relative density and punch pressure stand for the whole
frictionless compact; forces per unit thickness (N/mm) and energies are those of one disc (multiply
by the number of discs). Adaptive increments grow with easy Newton convergence, so the cell, which
converges more easily, takes a different (coarser) increment sequence than the compact; on coarse
meshes P(rho) depends on it by about 1-2% at rho = 0.95 (fineness 10). For a like-for-like
comparison fix the increment (``initial_increment = max_increment``, scaled), as this benchmark
does.

Measured (2 shared cores, fineness 10, h0/400): the cell is within 1.1e-3 of (b) and within
4.8e-3 of (a) at the four densities, at 1/10 to 1/12 of the wall time; at fineness 12 (a) and
the cell differ by 3.5% at rho = 0.95 (particle-punch friction), at fineness 6 by 7.1%.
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
friction = {friction}
wall_friction = 0.0
[mesh]
fineness = {fineness}
rotation = 0.0
[loading]
target_density = 0.95
punch_speed = 1.0
unload = false
[solver]
kind = "implicit"
initial_increment = {increment}
max_increment = {increment}
[output]
record_every = 1
fields_every = 100000
"""
DENSITIES = (0.80, 0.85, 0.90, 0.95)
DIAMETER = 2.0


def press(packing: packings.Packing, friction: float, fineness: float, increments: int):
    """Punch pressures at DENSITIES (MPa), wall time (s), increments and elements of one run."""
    scene = parse_scene(
        SCENE.format(
            friction=friction, fineness=fineness, increment=packing.die.height / increments
        )
    )
    recorder = MemoryRecorder()
    start = time.perf_counter()
    summary = run_compaction(scene, packing, recorder, progress=None)
    wall = time.perf_counter() - start
    rho = recorder.column("relative_density")
    pressure = np.interp(DENSITIES, rho, recorder.column("punch_pressure_MPa"))
    return pressure, wall, summary["statistics"]["steps"], summary["model"]["elements"]


def main() -> None:
    fineness = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    increments = int(sys.argv[2]) if len(sys.argv) > 2 else 400
    compact = packings.tetragonal(n=16, diameter=DIAMETER, material="Cu")
    cell = packings.unit_cell(compact)
    press(cell, 0.0, fineness, increments)  # warm-up: numba loading
    runs = {
        "a": press(compact, 0.2, fineness, increments),
        "b": press(compact, 0.0, fineness, increments),
        "c": press(cell, 0.0, fineness, increments),
    }
    print(
        f"tetragonal Cu, d = {DIAMETER:g} mm, fineness {fineness:g}, increments of h0/{increments}"
    )
    print("(a) 4 x 4, mu = 0.2   (b) 4 x 4, mu = 0   (c) unit cell, mu = 0")
    print("rho    P_a (MPa)  P_b (MPa)  P_c (MPa)  (c - a)/a  (c - b)/b")
    (p_a, *_), (p_b, *_), (p_c, *_) = runs.values()
    for k, rho in enumerate(DENSITIES):
        print(
            f"{rho:.2f}  {p_a[k]:9.3f}  {p_b[k]:9.3f}  {p_c[k]:9.3f}  "
            f"{(p_c[k] - p_a[k]) / p_a[k]:+.2e}  {(p_c[k] - p_b[k]) / p_b[k]:+.2e}"
        )
    for name, (_, wall, steps, elements) in runs.items():
        print(f"({name}) wall time {wall:7.2f} s, {steps} increments, {elements} elements")
    wall_c = runs["c"][1]
    print(f"cost ratio a / c = {runs['a'][1] / wall_c:.1f}, b / c = {runs['b'][1] / wall_c:.1f}")


if __name__ == "__main__":
    main()
