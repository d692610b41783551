"""cu-packings-2d: Cu discs from four initial packings pressed to high density.

Run from the repository root::

    python -m studies.cu_packings_2d.compute --quick -o runs/cu_packings_2d_quick
    python -m studies.cu_packings_2d.compute -o runs/cu_packings_2d        # the paper's sizes

Writes one run folder per packing (``OUT/<packing>/``, see :mod:`mpfem.results.files`) and
``OUT/results.json`` with what the figures and the tests read: the loading curves' pressures at
round densities, double-log and Heckel fits, the steepening of P(rho), the particles'
non-affine displacement (sliding and rearrangement) and the coordination numbers at the paper's
stage densities. A finished run is reused when the script is run again with the same settings.

Material: ``paper_material("cu-packings-2d", "Cu")`` of mpfem/data/materials.toml (E = 120 GPa,
nu = 0.30, C = 448 MPa, n = 0.126 as the paper gives them; 8.96 g/cm^3, a handbook value);
friction as the paper's: mu = 0.2 between particles and against the punches, smooth die wall.
The paper ran MSC Marc's explicit solver "under quasi-static conditions". The quick size does
the same (explicit, F-bar quads, faceted contact: what its README numbers and the trend tests
were measured with); the paper's size runs on the library's default path for quasi-static
scenes, implicit backward-Euler dynamics with automatic mass scaling and the smooth contact
surface, and its HCP packing is the paper's mirror-walled one (:func:`packings.hcp_mirror`, 4
rows of 5, rho0 0.8731 against the paper's 0.876) on unturned meshes (a half disc's cut must run
along a line of nodes).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

import packings
from mpfem.analysis import contact_network
from mpfem.scene import (
    ContactSpec,
    LoadingSpec,
    MeshSpec,
    OutputSpec,
    Scene,
    paper_material,
)
from packings.deposit import deposit
from packings.sizes import monodisperse
from studies import common

DIAMETER = 2.0  # mm
COPPER = paper_material("cu-packings-2d", "Cu")
LEVELS = (0.80, 0.85, 0.90, 0.95, 0.97, 0.99)
# stage densities of the paper's Fig. 4 (the first is the initial packing)
STAGES = {
    "tetragonal": (0.782, 0.801, 0.851, 0.900, 0.986),
    "hcp": (0.876, 0.899, 0.930, 0.962, 0.989),
    "honeycomb": (0.602, 0.701, 0.799, 0.901, 0.990),
    "random": (0.714, 0.800, 0.900, 0.990),
}
LATTICES = {"tetragonal": packings.tetragonal, "hcp": packings.hcp, "honeycomb": packings.honeycomb}
SLIDING_DENSITY = 0.85  # density at which the non-affine displacement is compared


@dataclass(frozen=True)
class Size:
    """One size of the study: packing sizes, mesh, loading and explicit-solver settings."""

    discs: dict[str, int]
    fineness: float
    target_density: float
    punch_speed: float  # mm/s
    target_time_step: float  # s, mass scaling (0: none)
    record_every: int
    fields_every: int
    # [mesh] rotation (fraction of the boundary node spacing); None: the scene default (0.25 from
    # fineness 12 on). Unturned lattice meshes start every contact vertex against vertex and
    # P(rho) rises in steps (README, "Mesh")
    rotation: float | None = None
    # "explicit": the studies' explicit solver (mass scaling to target_time_step, faceted contact);
    # "default": the scene defaults for a quasi-static scene (implicit backward Euler, smooth)
    solver: str = "explicit"
    # the HCP packing: "box" (packings.hcp, fitted to the die walls) or "mirror" (hcp_mirror)
    hcp: str = "box"
    # the random packing's deposition (packings.deposit): seed, disc-disc friction and rolling
    # resistance during the filling, the knobs of its looseness (README, "Packings")
    random_seed: int = 1
    random_friction: float = 0.5
    random_rolling_friction: float = 0.0


QUICK = Size(
    discs={"tetragonal": 16, "hcp": 20, "honeycomb": 24, "random": 24},
    fineness=6.0,
    target_density=0.97,
    punch_speed=2000.0,
    target_time_step=6e-8,
    record_every=1,
    fields_every=5,
    rotation=0.25,
)
FULL = Size(
    discs={"tetragonal": 16, "hcp": 20, "honeycomb": 80, "random": 65},
    fineness=20.0,  # 300 elements, 321 nodes per disc: the paper's mesh
    target_density=0.99,
    punch_speed=1.0,  # the implicit path: the automatic mass scaling sets the inertia
    target_time_step=0.0,
    record_every=1,
    fields_every=5,
    solver="default",
    hcp="mirror",
    # mean rho0 of seeds 1-16 with these 0.6924 +- 0.0056 (the paper's 0.691; free rolling,
    # friction 0.5: 0.7247 +- 0.0036); seed 8, 0.6893, is the one nearest the paper's
    random_seed=8,
    random_friction=0.7,
    random_rolling_friction=0.5,
)
HCP_MIRROR = (4, 5)  # rows, whole discs of an even row: 20 disc areas


def build_packing(kind: str, n: int, size: Size = QUICK) -> packings.Packing:
    """The initial packing of ``n`` discs: a lattice (HCP as ``size.hcp`` says: "box", the
    die-fitted lattice, or "mirror", :data:`HCP_MIRROR`), or for ``random`` gravity deposition
    with the size's seed, friction and rolling resistance."""
    if kind == "hcp" and size.hcp == "mirror":
        rows, columns = HCP_MIRROR
        if rows * columns != n:
            raise ValueError(f"the mirror-walled HCP packing holds {rows * columns} discs, not {n}")
        return packings.hcp_mirror(rows, columns, diameter=DIAMETER, material="Cu")
    if kind == "random":
        return deposit(
            monodisperse(n, DIAMETER),
            materials=np.full(n, "Cu"),
            seed=size.random_seed,
            friction=size.random_friction,
            rolling_friction=size.random_rolling_friction,
        )
    return LATTICES[kind](n=n, diameter=DIAMETER, material="Cu")


def scene_for(size: Size, kind: str = "tetragonal") -> Scene:
    """The scene of one packing ``kind``: the same for the four, except that half discs on
    mirror walls (the mirror-walled HCP) need unturned meshes."""
    rotation = 0.0 if kind == "hcp" and size.hcp == "mirror" else size.rotation
    solver, surface = common.solver_and_surface(size.solver, size.target_time_step)
    return common.study_scene(
        {"Cu": COPPER},
        contact=ContactSpec(friction=0.2, wall_friction=0.0, surface=surface),
        mesh=MeshSpec(fineness=size.fineness, rotation=rotation),
        loading=LoadingSpec(
            target_density=size.target_density, punch_speed=size.punch_speed, unload=False
        ),
        solver=solver,
        output=OutputSpec(record_every=size.record_every, fields_every=size.fields_every),
    )


def analyse(folder: Path, kind: str, summary: dict) -> dict:
    """Derived numbers of one packing's run (see the module docstring)."""
    rho, pressure = common.loading_curve(folder)
    run = common.open_run(folder)
    start = run.snapshot(0)
    at = common.snapshot_index_at_density(run, SLIDING_DENSITY)
    shift = common.non_affine_displacement(start, run.snapshot(at)) / DIAMETER
    p085, p095 = common.pressure_at(rho, pressure, (0.85, 0.95))
    quasi = common.quasi_static_start(folder)
    stages = {}
    for density in STAGES[kind][1:]:
        if density > rho.max() + 0.005:
            continue
        k = common.snapshot_index_at_density(run, density)
        cn = contact_network(run.snapshot(k)).coordination_numbers(walls=True)
        stages[f"{density:.3f}"] = {
            "relative_density": common.snapshot_density(run, k),
            "coordination": np.bincount(cn, minlength=9).tolist(),
        }
    final_cn = contact_network(run.snapshot(common.snapshot_index_at_density(run, rho.max())))
    final_counts = np.bincount(final_cn.coordination_numbers(walls=True), minlength=9)
    return {
        "particles": int(run.packing.n_particles),
        "initial_density_discs": float(run.packing.relative_density()),
        "initial_density_mesh": float(rho[0]),
        "final_density": float(rho[-1]),
        "pressure_at": dict(
            zip(map(str, LEVELS), common.pressure_at(rho, pressure, LEVELS), strict=True)
        ),
        # fits on the quasi-static part of the loading (KE / IE <= 5% from there on), and on
        # every row above 1 MPa (the explicit start-up included) for comparison
        "quasi_static_from": {"density": float(rho[quasi]), "pressure_MPa": float(pressure[quasi])},
        "fits": common.fits(rho[quasi:], pressure[quasi:], initial_density=float(rho[0])),
        "fits_from_1MPa": common.fits(rho, pressure),
        # mean dP/drho (MPa) from the start to rho = 0.85 and from 0.85 to 0.95
        "slope_below_085": (p085 - pressure[0]) / (0.85 - rho[0]) if p085 is not None else None,
        "slope_085_095": (p095 - p085) / 0.10 if p095 is not None else None,
        "non_affine_at_085": {
            "density": common.snapshot_density(run, at),
            "rms_diameters": float(np.sqrt(np.mean(shift**2))),
            "max_diameters": float(shift.max()),
        },
        "coordination_at_stages": stages,
        "final_coordination": final_counts.tolist(),
        "final_fraction_cn_5_6": float(final_counts[5:7].sum() / final_counts.sum()),
        "wall_time_s": summary["statistics"]["wall_time_s"],
        "steps": summary["statistics"]["steps"],
        "max_kinetic_to_internal": summary["statistics"]["max_kinetic_to_internal"],
        "warnings": summary.get("warnings", []),
    }


def main(argv: list[str] | None = None) -> dict:
    """Run the study; returns what it writes to ``OUT/results.json``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the small size the tests use")
    parser.add_argument("-o", "--output", required=True, help="output folder")
    parser.add_argument("--only", nargs="*", choices=list(STAGES), help="these packings only")
    common.add_fineness_option(parser)
    common.add_jobs_option(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    size = common.size_with_fineness(QUICK if args.quick else FULL, args.fineness)
    out = Path(args.output)
    results: dict = {"size": "quick" if args.quick else "full", "settings": asdict(size)}
    results["cases"] = {}
    kinds = args.only or list(STAGES)
    cases = {
        kind: (out / kind, scene_for(size, kind), build_packing(kind, size.discs[kind], size))
        for kind in kinds
    }
    start = time.perf_counter()
    summaries = common.run_cases(cases, args.jobs, progress=None if args.quiet else print)
    print(f"runs: {time.perf_counter() - start:.1f} s")
    for kind in kinds:
        results["cases"][kind] = analyse(out / kind, kind, summaries[kind])
    common.write_json(out / "results.json", results)
    return results


if __name__ == "__main__":
    main()
