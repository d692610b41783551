"""Implicit vs explicit punch pressure of the 4 x 4 tetragonal Cu compact at rho = 0.85, 0.90, 0.95.

Run: ``python benchmarks/bench_compaction_solvers.py [fineness] [speeds] [elements]``
(defaults ``12 1000,2000 fbar``; speeds in mm/s and elements comma-separated). Both solvers
press the 16-disc tetragonal packing of cu-packings-2d (E = 120 GPa, nu = 0.3, C = 448 MPa,
n = 0.126, mu = 0.2 particle-particle and particle-punch, smooth die wall, 8.96 g/cm^3) to
rho = 0.96 without release; the implicit run with increments of at most h0 / 400, each explicit
run at the given punch speed without mass scaling, with the F-bar 2x2-Gauss element of the
implicit solver ("fbar") or the one-point element with hourglass control ("onepoint").
Prints per explicit run the three pressures, their relative difference to the implicit ones,
wall times, the largest kinetic / internal energy ratio and the hourglass energy fraction, and
at peak load (rho = 0.96) the particle-centroid symmetry of each run: the largest distance from
a centroid's mirror image about x = W/2 (and about the compact's mid-height) to the nearest
centroid, and the largest centroid distance between the explicit and the implicit run, all in
particle diameters.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from cu_scene import cu_scene

import packings
from mpfem.compaction import run_compaction
from mpfem.results import MemoryRecorder

DENSITIES = (0.85, 0.90, 0.95)
DIAMETER = 2.0


def peak_snapshot(recorder: MemoryRecorder):
    """The field snapshot at the end of the loading stage."""
    end_of_load = max(row["step"] for row in recorder.rows if row["stage"] == "load")
    return next(s for s in recorder.snapshots if s.step == end_of_load)


def centroids(recorder: MemoryRecorder) -> np.ndarray:
    """Particle centroids (mean node position per particle) at peak load, (16, 2) mm."""
    peak = peak_snapshot(recorder)
    body = peak.cell_data["body_id"]
    node_body = np.zeros(peak.nodes.shape[0], dtype=int)
    node_body[peak.elements.ravel()] = np.repeat(body, 4)
    count = np.bincount(node_body)
    return np.stack([np.bincount(node_body, peak.nodes[:, k]) / count for k in (0, 1)], axis=1)


def mirror_misfit(centre: np.ndarray, axis: int, middle: float) -> float:
    """Largest distance (particle diameters) from a mirrored centroid to the nearest centroid."""
    image = centre.copy()
    image[:, axis] = 2.0 * middle - image[:, axis]
    distance = np.linalg.norm(image[:, None, :] - centre[None, :, :], axis=2)
    return float(distance.min(axis=1).max() / DIAMETER)


def symmetry(recorder: MemoryRecorder, width: float) -> tuple[float, float]:
    """Left-right and top-bottom mirror misfits of the peak-load centroids (diameters)."""
    centre = centroids(recorder)
    peak = peak_snapshot(recorder)
    mid_height = 0.5 * (peak.nodes[:, 1].min() + peak.nodes[:, 1].max())
    return mirror_misfit(centre, 0, 0.5 * width), mirror_misfit(centre, 1, mid_height)


def loading(speed: float) -> dict:
    """The [loading] table at punch ``speed`` mm/s."""
    return {"target_density": 0.96, "punch_speed": speed, "unload": False}


def pressures(kind: str, fineness: float, speed: float, options: dict):
    """Punch pressures at DENSITIES (MPa, interpolated), the summary, recorder, wall time (s)."""
    packing = packings.tetragonal(n=16, diameter=DIAMETER, material="Cu")
    scene = cu_scene(fineness, loading(speed), {"kind": kind, **options})
    recorder = MemoryRecorder()
    start = time.perf_counter()
    summary = run_compaction(scene, packing, recorder, progress=None)
    wall = time.perf_counter() - start
    rho = recorder.column("relative_density")
    pressure = recorder.column("punch_pressure_MPa")
    return np.interp(DENSITIES, rho, pressure), summary, recorder, wall


def main() -> None:
    fineness = float(sys.argv[1]) if len(sys.argv) > 1 else 12.0
    speeds = [float(s) for s in (sys.argv[2] if len(sys.argv) > 2 else "1000,2000").split(",")]
    elements = (sys.argv[3] if len(sys.argv) > 3 else "fbar").split(",")
    width = float(packings.tetragonal(n=16, diameter=DIAMETER, material="Cu").die.width)
    implicit, _, implicit_run, implicit_wall = pressures(
        "implicit", fineness, 1.0, {"max_increment": 0.02}
    )
    left_right, top_bottom = symmetry(implicit_run, width)
    print(f"4 x 4 tetragonal Cu, fineness {fineness:g}; implicit wall time {implicit_wall:.1f} s")
    print(f"implicit peak-load mirror misfit: left-right {left_right:.2e}, top-bottom "
          f"{top_bottom:.2e} diameters")  # fmt: skip
    for element in elements:
        for speed in speeds:
            explicit, summary, run, wall = pressures(
                "explicit", fineness, speed, {"element": element}
            )
            print(f"\nexplicit element {element!r}, punch speed {speed:g} mm/s")
            print("rho    implicit P (MPa)  explicit P (MPa)  (explicit - implicit) / implicit")
            for rho, p_i, p_e in zip(DENSITIES, implicit, explicit, strict=True):
                print(f"{rho:.2f}   {p_i:14.2f}  {p_e:16.2f}  {(p_e - p_i) / p_i:+.4f}")
            stats, energies = summary["statistics"], summary["energies"]
            left_right, top_bottom = symmetry(run, width)
            shift = np.linalg.norm(centroids(run) - centroids(implicit_run), axis=1).max()
            print(
                f"wall time {wall:.1f} s ({stats['steps']} steps of {stats['time_step_s']:.3e} s)"
                f"; max KE / IE {stats['max_kinetic_to_internal']:.2e}, hourglass / IE "
                f"{energies['hourglass_to_internal']:.2e}"
            )
            print(
                f"peak-load mirror misfit: left-right {left_right:.2e}, top-bottom "
                f"{top_bottom:.2e}; largest centroid distance to implicit "
                f"{shift / DIAMETER:.2e} diameters"
            )


if __name__ == "__main__":
    main()
