"""The README main job: 16-disc tetragonal Cu compaction to rho = 0.95 and release (implicit).

Run: ``python benchmarks/bench_compaction_main_job.py [fineness]`` (default 8). Writes the
packing and scene into a temporary folder and runs :func:`mpfem.compaction.run_scene` on them,
as ``mpfem run`` will; prints the scene, wall time (numba compilation included when the cache
is cold), steps, iterations, cutbacks and the final figures.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import packings
from mpfem.compaction import run_scene
from mpfem.results import MemoryRecorder
from mpfem.scene import Scene, build_scene, load_scene, paper_material


def scene(fineness: float) -> Scene:
    """The main job's scene at mesh ``fineness``: Cu of cu-packings-2d (mpfem/data/materials.toml),
    mu = 0.2 particle-particle and particle-punch, smooth die wall, implicit, largest increment
    0.2 mm (h0 / 40)."""
    return build_scene(
        "tetragonal16.json",
        {"Cu": paper_material("cu-packings-2d", "Cu")},
        contact={"friction": 0.2, "wall_friction": 0.0},
        mesh={"fineness": fineness},
        loading={"target_density": 0.95, "punch_speed": 1.0, "unload": True},
        solver={"kind": "implicit", "max_increment": 0.2},
        output={"record_every": 1, "fields_every": 10},
    )


def main() -> None:
    fineness = float(sys.argv[1]) if len(sys.argv) > 1 else 8.0
    with tempfile.TemporaryDirectory() as folder:
        packings.save(
            packings.tetragonal(n=16, diameter=2.0, material="Cu"),
            Path(folder) / "tetragonal16.json",
        )
        text = scene(fineness).to_toml()
        (Path(folder) / "scene.toml").write_text(text)
        print(text)
        start = time.perf_counter()
        summary = run_scene(load_scene(Path(folder) / "scene.toml"), MemoryRecorder(), None)
        wall = time.perf_counter() - start
    stats = summary["statistics"]
    print(f"{summary['model']['elements']} elements, {summary['model']['nodes']} nodes")
    print(
        f"status {summary['status']}: wall time {wall:.1f} s, steps {stats['steps']}, "
        f"iterations {stats['iterations']}, cutbacks {stats['cutbacks']}"
    )
    print(
        f"peak rho {summary['peak']['relative_density']:.4f} at "
        f"{summary['peak']['punch_pressure_MPa']:.1f} MPa, springback "
        f"{summary['springback']['relative']}, warnings {summary['warnings']}"
    )


if __name__ == "__main__":
    main()
