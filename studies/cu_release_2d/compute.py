"""cu-release-2d: equal Cu discs pressed to 800 MPa and released.

Run from the repository root::

    python -m studies.cu_release_2d.compute --quick -o runs/cu_release_2d_quick
    python -m studies.cu_release_2d.compute -o runs/cu_release_2d          # the full size

One run (``OUT/compact/``, a normal run folder) of a gravity-deposited packing of equal discs
(d = 1 mm, seed 1) to a punch pressure of 800 MPa, then released until the punch force
vanishes: explicit with faceted contact at the quick size (what its README numbers and the
tests were measured with), on the default quasi-static path (implicit backward Euler, smooth
contact) at the full size. ``OUT/results.json`` holds the loading curve's stages, the
double-log fit, the residual stress after release (particle surface layer against interior,
per particle against height) and the springback. The paper does not state its number of
particles; the full size uses 100.

Material: ``paper_material("cu-release-2d", "Cu")`` of mpfem/data/materials.toml, the paper's
Table 1 (E = 128 GPa, nu = 0.33, C = 575.3 MPa, n = 0.237; 8.96 g/cm^3, a handbook value);
mu = 0.2 between particles and on the punches, smooth die.
"""

from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from mpfem.analysis import Snapshot, particle_statistics
from mpfem.scene import ContactSpec, LoadingSpec, MeshSpec, OutputSpec, Scene, paper_material
from packings.deposit import deposit
from packings.sizes import monodisperse
from studies import common

DIAMETER = 1.0  # mm
COPPER = paper_material("cu-release-2d", "Cu")
LOAD_PRESSURES = (10.0, 200.0, 400.0, 600.0, 800.0)  # MPa, the paper's snapshots in loading
RELEASE_PRESSURES = (500.0, 300.0, 100.0, 0.0)  # MPa, and in release
PEAK_PRESSURE = 800.0


@dataclass(frozen=True)
class Size:
    """Particles, mesh and explicit-solver settings of one size of the study."""

    discs: int
    fineness: float
    punch_speed: float  # mm/s
    target_time_step: float  # s (0: no mass scaling)
    record_every: int
    fields_every: int
    solver: str = "explicit"  # or "default" (common.solver_and_surface)


QUICK = Size(20, 6.0, 1000.0, 3e-8, 1, 4)
# fineness 16: 192 elements per disc (paper 132); the default (implicit) path, at 1 mm/s: the
# automatic mass scaling sets the inertia
FULL = Size(100, 16.0, 1.0, 0.0, 1, 5, solver="default")


def scene_for(size: Size) -> Scene:
    """The scene of the run."""
    solver, surface = common.solver_and_surface(size.solver, size.target_time_step)
    return common.study_scene(
        {"Cu": COPPER},
        contact=ContactSpec(friction=0.2, wall_friction=0.0, surface=surface),
        mesh=MeshSpec(fineness=size.fineness),
        loading=LoadingSpec(
            target_pressure=PEAK_PRESSURE, punch_speed=size.punch_speed, unload=True
        ),
        solver=solver,
        output=OutputSpec(record_every=size.record_every, fields_every=size.fields_every),
    )


def surface_elements(snapshot: Snapshot) -> np.ndarray:
    """Mask of the elements that own a segment of their particle's surface, (n_elements,)."""
    segments = snapshot.boundary.segments
    on_surface = np.zeros(snapshot.nodes.shape[0], dtype=bool)
    on_surface[segments.ravel()] = True
    return on_surface[snapshot.quads].sum(axis=1) >= 2


def stress_layers(snapshot: Snapshot) -> dict:
    """Area-weighted mean von Mises stress (MPa) of surface-layer and interior elements."""
    surface = surface_elements(snapshot)
    area = np.abs(snapshot.element_areas)
    stress = snapshot.cell_field("von_mises")
    return {
        "surface_MPa": float(np.average(stress[surface], weights=area[surface])),
        "interior_MPa": float(np.average(stress[~surface], weights=area[~surface])),
    }


def residual_fractions(peak: Snapshot, released: Snapshot) -> dict:
    """Released over peak von Mises stress of surface-layer and interior elements (-).

    Both snapshots are of the same mesh, so elements pair up one to one; each fraction is the
    area-weighted mean released stress over the area-weighted mean peak stress of its layer.
    """
    surface = surface_elements(released)
    area = np.abs(released.element_areas)
    before, after = peak.cell_field("von_mises"), released.cell_field("von_mises")
    return {
        name: float(np.sum(area[m] * after[m]) / np.sum(area[m] * before[m]))
        for name, m in (("surface", surface), ("interior", ~surface))
    }


def stages(rho: np.ndarray, pressure: np.ndarray) -> dict:
    """Density gained in three pressure ranges: rearrangement, plastic deformation, bulk.

    Rearrangement: P below 10 MPa (the paper's first snapshot); bulk: rho above 0.95 (where
    the paper's third stage starts). Returned as densities at the bounds and the mean slopes
    drho/dP (1/MPa) of each range.
    """
    p10 = float(np.interp(10.0, pressure, rho)) if pressure.max() > 10.0 else float(rho[-1])
    rho_bulk = min(0.95, float(rho.max()))
    p_bulk = common.pressure_at(rho, pressure, [rho_bulk])[0]
    return {
        "rho_start": float(rho[0]),
        "rho_at_10MPa": p10,
        "pressure_at_095_MPa": p_bulk,
        "slope_rearrangement": (p10 - rho[0]) / 10.0,
        "slope_plastic": (rho_bulk - p10) / (p_bulk - 10.0) if p_bulk else None,
        "slope_bulk": (rho.max() - rho_bulk) / (pressure.max() - p_bulk) if p_bulk else None,
    }


def analyse(folder: Path, summary: dict) -> dict:
    """Derived numbers of the run (see the module docstring)."""
    rho, pressure = common.loading_curve(folder)
    quasi = common.quasi_static_start(folder)
    run = common.open_run(folder)
    peak = run.snapshot(run.snapshot_near_pressure(PEAK_PRESSURE, "load"))
    final = run.snapshot(-1)
    particles = {}
    for name, snapshot in (("peak", peak), ("released", final)):
        stats = particle_statistics(snapshot)
        particles[name] = {
            "height_mm": stats.centroid[:, 1].tolist(),
            "mean_von_mises_MPa": stats.mean.tolist(),
            "height_stress_correlation": float(np.corrcoef(stats.centroid[:, 1], stats.mean)[0, 1]),
            **stress_layers(snapshot),
        }
    return {
        "residual_fraction": residual_fractions(peak, final),
        "particles": int(run.packing.n_particles),
        "initial_density_discs": float(run.packing.relative_density()),
        "stages": stages(rho, pressure),
        # fits on the quasi-static part of the loading (KE / IE <= 5% from there on), and on
        # every row above 1 MPa (the explicit start-up included) for comparison
        "quasi_static_from": {"density": float(rho[quasi]), "pressure_MPa": float(pressure[quasi])},
        "fits": common.fits(rho[quasi:], pressure[quasi:], initial_density=float(rho[0])),
        "fits_from_1MPa": common.fits(rho, pressure),
        "peak_pressure_MPa": float(pressure.max()),
        "peak_density": float(rho.max()),
        "final_stage": final.stage,
        "final_punch_pressure_MPa": final.punch_pressure,
        "springback": summary.get("springback"),
        "particle_stress": particles,
        "wall_time_s": summary["statistics"]["wall_time_s"],
        "steps": summary["statistics"]["steps"],
        "warnings": summary.get("warnings", []),
    }


def build_packing(size: Size):
    """Gravity deposition of ``size.discs`` equal Cu discs (seed 1)."""
    return deposit(monodisperse(size.discs, DIAMETER), materials=np.full(size.discs, "Cu"), seed=1)


def main(argv: list[str] | None = None) -> dict:
    """Run the study; returns what it writes to ``OUT/results.json``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the small size the tests use")
    parser.add_argument("-o", "--output", required=True, help="output folder")
    common.add_fineness_option(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    size = common.size_with_fineness(QUICK if args.quick else FULL, args.fineness)
    out = Path(args.output)
    summary = common.run_case(
        out / "compact",
        scene_for(size),
        build_packing(size),
        progress=None if args.quiet else print,
    )
    results = {"size": "quick" if args.quick else "full", "settings": asdict(size)}
    results.update(analyse(out / "compact", summary))
    common.write_json(out / "results.json", results)
    return results


if __name__ == "__main__":
    main()
