"""feal-3d in 2D: soft/hard disc mixtures, natural vs vibrated packing, to 200 MPa, hold, release.

Run from the repository root::

    python -m studies.feal_2d.compute --quick -o runs/feal_2d_quick
    python -m studies.feal_2d.compute -o runs/feal_2d

Two runs (``OUT/natural/`` and ``OUT/vibrated/``) of equal discs (d = 1 mm), 25 wt% soft
(Al-like) and 75 wt% hard (Fe-like), gravity-deposited with the same seed, the second shaken
while it settles; each pressed to a punch pressure of 200 MPa, held, released: explicit with
faceted contact at the quick size (what its README numbers and the tests were measured with),
on the default quasi-static path (implicit backward Euler, smooth contact) at the full size.
``OUT/results.json`` holds the densities at the paper's pressures (7, 50, 100, 200 MPa), soft
against hard statistics of von Mises stress and plastic strain at 200 MPa and after release,
layer densities (bottom, middle, top) at 200 MPa, and residual stress next to the die wall
against the interior.

Materials: ``paper_material("feal-3d", "soft")`` and ``"hard"`` of mpfem/data/materials.toml,
the paper's Table 1 (densities 2.70 and 7.87 g/cm^3 are handbook values the paper does not
give), mu = 0.2, smooth die wall.
The paper's vibration settings are not given; the shaking here is 60 Hz at a quarter of a
diameter for 1 s during the fill.
"""

from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from mpfem.analysis import Snapshot, layer_densities, material_statistics, particle_statistics
from mpfem.scene import ContactSpec, LoadingSpec, MeshSpec, OutputSpec, Scene, paper_material
from packings import Vibration, assign_by_mass
from packings.deposit import deposit
from packings.sizes import monodisperse
from studies import common

DIAMETER = 1.0  # mm
SOFT = paper_material("feal-3d", "soft")
HARD = paper_material("feal-3d", "hard")
SOFT_MASS_FRACTION = 0.25
PRESSURES = (7.0, 50.0, 100.0, 200.0)  # MPa, the paper's Fig. 3 stages
PEAK_PRESSURE = 200.0
PACKINGS = {"natural": False, "vibrated": True}  # name -> shaken while filling
VIBRATION = Vibration(
    frequency_hz=60.0, amplitude_mm=0.25 * DIAMETER, duration_s=1.0, during_fill=True
)


@dataclass(frozen=True)
class Size:
    """Particles, mesh and explicit-solver settings of one size of the study."""

    discs: int
    fineness: float
    punch_speed: float  # mm/s
    target_time_step: float  # s (0: no mass scaling)
    hold_time: float  # s
    record_every: int
    fields_every: int
    solver: str = "explicit"  # or "default" (common.solver_and_surface)


QUICK = Size(32, 6.0, 2000.0, 3e-8, 1e-4, 1, 4)
# the default (implicit) path at 1 mm/s, the automatic mass scaling setting the inertia; the
# hold keeps the punch still over the same travel-equivalent time as at 250 mm/s (0.25 mm)
FULL = Size(200, 12.0, 1.0, 0.0, 0.25, 1, 5, solver="default")


def build_packing(vibrated: bool, discs: int, seed: int = 1):
    """Equal discs, soft/hard by mass, deposited with or without shaking (same seed for both)."""
    rng = np.random.default_rng(seed)
    diameters = monodisperse(discs, DIAMETER)
    mixture = assign_by_mass(
        diameters,
        {"soft": SOFT_MASS_FRACTION, "hard": 1.0 - SOFT_MASS_FRACTION},
        {"soft": SOFT.density, "hard": HARD.density},
        rng,
    )
    packing = deposit(
        diameters,
        materials=mixture.material,
        densities=mixture.densities,
        seed=seed,
        vibration=VIBRATION if vibrated else None,
    )
    packing.meta["mixture"] = mixture.to_meta()
    return packing


def scene_for(size: Size) -> Scene:
    """The scene shared by both packings."""
    solver, surface = common.solver_and_surface(size.solver, size.target_time_step)
    return common.study_scene(
        {"soft": SOFT, "hard": HARD},
        contact=ContactSpec(friction=0.2, wall_friction=0.0, surface=surface),
        mesh=MeshSpec(fineness=size.fineness),
        loading=LoadingSpec(
            target_pressure=PEAK_PRESSURE,
            punch_speed=size.punch_speed,
            hold_time=size.hold_time,
            unload=True,
        ),
        solver=solver,
        output=OutputSpec(record_every=size.record_every, fields_every=size.fields_every),
    )


def by_material(snapshot: Snapshot) -> dict:
    """Soft and hard statistics of von Mises stress (MPa) and equivalent plastic strain."""
    out = {}
    for field in ("von_mises", "equivalent_plastic_strain"):
        for label, stats in material_statistics(snapshot, field).items():
            out.setdefault(label, {})[field] = asdict(stats)
    return out


def wall_and_interior(snapshot: Snapshot) -> dict:
    """Mean particle von Mises stress (MPa) of particles within one diameter of a side wall
    (by centroid) and of the others."""
    stats = particle_statistics(snapshot)
    x = stats.centroid[:, 0]
    near = (x < DIAMETER) | (x > snapshot.die_width - DIAMETER)
    return {
        "near_wall_MPa": float(np.average(stats.mean[near], weights=stats.area[near])),
        "interior_MPa": float(np.average(stats.mean[~near], weights=stats.area[~near])),
        "near_wall_particles": int(near.sum()),
    }


def analyse(folder: Path, summary: dict) -> dict:
    """Derived numbers of one run (see the module docstring)."""
    rows = common.read_rows(folder)
    load = [r for r in rows if r["stage"] == "load"]
    rho = np.array([float(r["relative_density"]) for r in load])
    pressure = np.array([float(r["punch_pressure_MPa"]) for r in load])
    run = common.open_run(folder)
    peak = run.snapshot(run.snapshot_near_pressure(PEAK_PRESSURE, "load"))
    released = run.snapshot(-1)
    layers = layer_densities(peak, 3)
    return {
        "particles": int(run.packing.n_particles),
        "initial_density_discs": float(run.packing.relative_density()),
        "mass_fractions": run.packing.meta.get("mixture", {}),
        "initial_density_mesh": float(rho[0]),
        "density_at_pressure": dict(
            zip(map(str, PRESSURES), common.density_at(rho, pressure, PRESSURES), strict=True)
        ),
        "peak_density": float(rho.max()),
        "final_density": float(rows[-1]["relative_density"]),
        "final_stage": str(rows[-1]["stage"]),
        "peak": {"materials": by_material(peak), "wall": wall_and_interior(peak)},
        "released": {"materials": by_material(released), "wall": wall_and_interior(released)},
        "layers_at_peak": dict(zip(layers.names, layers.density.tolist(), strict=True)),
        "springback": summary.get("springback"),
        "wall_time_s": summary["statistics"]["wall_time_s"],
        "steps": summary["statistics"]["steps"],
        "warnings": summary.get("warnings", []),
    }


def main(argv: list[str] | None = None) -> dict:
    """Run the study; returns what it writes to ``OUT/results.json``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the small size the tests use")
    parser.add_argument("-o", "--output", required=True, help="output folder")
    parser.add_argument("--seed", type=int, default=1, help="packing seed (default 1)")
    common.add_jobs_option(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    size = QUICK if args.quick else FULL
    out = Path(args.output)
    scene = scene_for(size)
    results: dict = {"size": "quick" if args.quick else "full", "settings": asdict(size)}
    results["seed"] = args.seed
    cases = {
        name: (out / name, scene, build_packing(vibrated, size.discs, args.seed))
        for name, vibrated in PACKINGS.items()
    }
    summaries = common.run_cases(cases, args.jobs, progress=None if args.quiet else print)
    for name in PACKINGS:
        results[name] = analyse(out / name, summaries[name])
    common.write_json(out / "results.json", results)
    return results


if __name__ == "__main__":
    main()
