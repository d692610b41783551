"""Time to mesh 174 and 1000 discs (structured and gmsh) and the quality of the meshes.

Run: ``python benchmarks/bench_mesh.py``. Discs sit on a square grid (pitch 1.2 mm), radii
uniform in [0.25, 0.5] mm (seed 0). "cold" includes building the unit-disc mesh (cache
cleared), "warm" reuses it. The element_size rows give every particle its own fineness, hence
its own unit mesh (one gmsh run per distinct radius).
"""

from __future__ import annotations

import time

import numpy as np

from mpfem.mesh import mesh_packing, mesh_quality, structured_unit_disc
from mpfem.mesh.gmsh_disc import gmsh_unit_disc
from packings.model import Die, Packing

PITCH = 1.2  # mm, larger than the largest diameter: no overlaps


def grid_packing(n: int, seed: int = 0) -> Packing:
    """n discs on a square grid, radii uniform in [0.25, 0.5] mm."""
    columns = int(np.ceil(np.sqrt(n)))
    index = np.arange(n)
    centres = PITCH * (np.stack([index % columns, index // columns], axis=1) + 0.5)
    radii = np.random.default_rng(seed).uniform(0.25, 0.5, n)
    rows = int(np.ceil(n / columns))
    return Packing(Die(PITCH * columns, PITCH * rows), centres, radii, np.full(n, "ti64"))


def timed(packing: Packing, repeats: int, **settings) -> tuple[float, object]:
    """Best wall time of ``repeats`` calls of ``mesh_packing(packing, **settings)``, s, and mesh."""
    best, mesh = np.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        mesh = mesh_packing(packing, **settings)
        best = min(best, time.perf_counter() - start)
    return best, mesh


def main() -> None:
    """Print timings and quality figures."""
    header = (
        f"{'kind':>10} {'n':>5} {'mode':>14} {'cold s':>8} {'warm s':>8} {'elements':>9} "
        f"{'nodes':>8} {'el/disc':>9} {'min SJ':>7} {'max AR':>7} {'max |dA|/A':>11}"
    )
    print(header)
    for kind, clear in (("structured", structured_unit_disc), ("gmsh", gmsh_unit_disc)):
        for n in (174, 1000):
            packing = grid_packing(n)
            for fineness in (12.0, 22.0):
                clear.cache_clear()
                cold, _ = timed(packing, 1, fineness=fineness, kind=kind)
                warm, mesh = timed(packing, 3, fineness=fineness, kind=kind)
                report(kind, n, f"fineness {fineness:g}", cold, warm, mesh)
            if kind == "gmsh" and n == 1000:
                continue  # 1000 distinct gmsh runs: see the 174-disc row for the per-run cost
            size = 2.0 * packing.radii.mean() / 12.0
            clear.cache_clear()
            cold, _ = timed(packing, 1, element_size=size, kind=kind)
            warm, mesh = timed(packing, 3, element_size=size, kind=kind)
            report(kind, n, f"h={size:.4f}mm", cold, warm, mesh)


def report(kind: str, n: int, mode: str, cold: float, warm: float, mesh) -> None:
    """One table row."""
    quality = mesh_quality(mesh)
    per_disc = (
        f"{quality.min_elements_per_body}"
        if quality.min_elements_per_body == quality.max_elements_per_body
        else f"{quality.min_elements_per_body}-{quality.max_elements_per_body}"
    )
    print(
        f"{kind:>10} {n:>5} {mode:>14} {cold:8.4f} {warm:8.4f} {quality.n_elements:>9} "
        f"{quality.n_nodes:>8} {per_disc:>9} {quality.min_scaled_jacobian:7.3f} "
        f"{quality.max_aspect_ratio:7.2f} {quality.max_relative_area_error:11.2e}"
    )


if __name__ == "__main__":
    main()
