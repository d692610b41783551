"""ti64-hvc-2d3d (2D part): high-velocity compaction of Ti-6Al-4V discs under displacement control.

Run from the repository root::

    python -m studies.ti64_hvc_2d.compute --quick -o runs/ti64_hvc_2d_quick
    python -m studies.ti64_hvc_2d.compute -o runs/ti64_hvc_2d        # the paper's sizes

One run per interparticle friction coefficient (``OUT/mu_<mu>/``, a normal run folder, see
:mod:`mpfem.results.files`) of one gravity-deposited packing of Gaussian-sized discs
(number-based D10/D50/D90 = 102/152/226 um, seed 1, the deposition defaults of
``mpfem pack random``): explicit, F-bar quads, mass scaling, the top punch following a linear
displacement-time curve, smooth die walls. The punch travel gives the paper's true strain,
ln(2440 / (2440 - 525)) = 0.2423, to the packing's own cavity height, over the paper's 2.0 ms,
so that strain and strain rate follow the paper's history at every size.

``OUT/results.json`` holds, per friction (see :func:`analyse`): initial and final density, the
density at true strain 0.24, the density-pressure curve, the Heckel fit and the mean pressure on
the density range common to all frictions (:func:`compare_frictions`), the impact energy per
unit mass E_m at round densities and at the end, the two-stage measures, energy ratios, wall
time, steps and warnings; besides them the initial density of a packing of the paper's size
(174 discs, die 2.0 mm) and the paper's experiment table (``ti64_hvc_experiment.csv`` here).

Pressure is the paper's: the bottom punch reaction over the die width (the top punch pressure
is kept too). Density is the library's box measure with the meshed solid area
(``relative_density``); E_m is the punch work over the simulated (meshed, unscaled) particle
mass, both per unit thickness (:func:`mpfem.analysis.energy.energy_per_mass`).

Material: ``paper_material("ti64-hvc-2d3d", "Ti64")`` of mpfem/data/materials.toml, the paper's
Table 2, Johnson-Cook without temperature (E = 112 GPa, nu = 0.34, A = 870 MPa, B = 632 MPa,
C = 0.032, n = 0.45, epdot0 = 1e-3 1/s), and its Table 1's theoretical density 4.42 g/cm^3.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

import packings
from mpfem.analysis.energy import energy_per_mass
from mpfem.fits import FitResult, fit_heckel
from mpfem.mesh.disc import divisions_for_fineness, structured_unit_disc
from mpfem.results.files import read_history
from mpfem.scene import ContactSpec, LoadingSpec, MeshSpec, OutputSpec, Scene, paper_material
from packings.deposit import deposit
from packings.sizes import gaussian
from studies import common

TI64 = paper_material("ti64-hvc-2d3d", "Ti64")
QUANTILES_MM = (0.102, 0.152, 0.226)  # number-based D10, D50, D90
PAPER_HEIGHT_MM = 2.440  # the paper's 2D box, 2000 x 2440 um
PAPER_DISPLACEMENT_MM = 0.525
DURATION_S = 2.0e-3
TRUE_STRAIN = math.log(PAPER_HEIGHT_MM / (PAPER_HEIGHT_MM - PAPER_DISPLACEMENT_MM))
REPORTED_STRAIN = 0.24  # true strain at which the paper's 2D model is nearly fully dense
LEVELS = (0.75, 0.80, 0.85, 0.90, 0.95, 0.97)  # densities of the pressure and E_m tables
REARRANGEMENT_PRESSURE = 0.05  # stage 1: pressure below this fraction of the yield stress A
EXPERIMENT = Path(__file__).with_name("ti64_hvc_experiment.csv")
G_CM3_TO_TONNE_MM3 = 1e-9
CURVE_POINTS = 200  # at most this many points of each curve in results.json


@dataclass(frozen=True)
class Size:
    """One size of the study: packing, mesh, frictions and explicit-solver settings."""

    discs: int
    width: float  # die width, mm
    seed: int  # of the diameters and of the deposition
    fineness: float
    frictions: tuple[float, ...]
    target_time_step: float  # s, mass scaling
    record_every: int
    fields_every: int
    true_strain: float = TRUE_STRAIN  # final ln(h0/h); the punch speed stays the paper's
    solver: str = "explicit"  # or "default" (common.solver_and_surface)


QUICK = Size(
    discs=40,
    width=1.0,
    seed=1,
    fineness=5.0,  # 21 elements per disc
    frictions=(0.01, 0.10, 0.30),
    target_time_step=2e-7,
    record_every=1,
    fields_every=20,
)
# the paper's 174 discs on the default path (implicit backward Euler with automatic mass scaling,
# smooth contact); fineness 12 (108 elements per disc against the paper's 414) from the mesh
# convergence in the README; the target time step is the explicit solver's (--solver explicit)
FULL = Size(
    discs=174,
    width=2.0,
    seed=1,
    fineness=12.0,
    frictions=(0.01, 0.10, 0.20, 0.30),
    target_time_step=3.7e-8,  # 2e-8 s at fineness 22, scaled with the element size
    record_every=1,
    fields_every=10,
    solver="default",
)


def build_packing(discs: int, width: float, seed: int) -> packings.Packing:
    """Gravity deposition of ``discs`` Gaussian-sized Ti64 discs into a die ``width`` mm wide."""
    rng = np.random.default_rng(seed)
    diameters, _ = gaussian(discs, *QUANTILES_MM, rng)
    return deposit(diameters, width=width, materials=np.full(discs, "Ti64"), seed=seed)


def punch_program(initial_height: float, true_strain: float) -> tuple[float, float]:
    """Punch travel (mm) and duration (s) for ``true_strain`` of a cavity ``initial_height`` mm.

    At the paper's strain the duration is the paper's 2.0 ms; another strain keeps the punch
    speed per unit cavity height (the paper's strain rate) and scales the duration.
    """
    travel = initial_height * (1.0 - math.exp(-true_strain))
    duration = DURATION_S * (1.0 - math.exp(-true_strain)) / (1.0 - math.exp(-TRUE_STRAIN))
    return travel, duration


def scene_for(size: Size, friction: float, initial_height: float) -> Scene:
    """The scene of one friction coefficient."""
    travel, duration = punch_program(initial_height, size.true_strain)
    solver, surface = common.solver_and_surface(size.solver, size.target_time_step)
    return common.study_scene(
        {"Ti64": TI64},
        contact=ContactSpec(friction=friction, wall_friction=0.0, surface=surface),
        mesh=MeshSpec(fineness=size.fineness),
        loading=LoadingSpec(
            punch_displacement=travel,
            displacement_curve=((0.0, 0.0), (duration, travel)),
            unload=False,
        ),
        solver=solver,
        output=OutputSpec(record_every=size.record_every, fields_every=size.fields_every),
    )


def loading_rows(folder: Path) -> dict[str, np.ndarray]:
    """The loading rows of a run as arrays: strain, density, pressures (MPa), energies (N mm/mm)."""
    rows = [r for r in read_history(folder / "history.csv") if r["stage"] == "load"]
    names = {
        "true_strain": "true_strain",
        "relative_density": "relative_density",
        "pressure": "bottom_pressure_MPa",
        "punch_pressure": "punch_pressure_MPa",
        "external_work": "external_work",
        "kinetic_energy": "kinetic_energy",
        "internal_energy": "internal_energy",
        "friction_dissipation": "friction_dissipation",
    }
    return {key: np.array([float(r[c]) for r in rows]) for key, c in names.items()}


def two_stages(rho: np.ndarray, pressure: np.ndarray) -> dict:
    """Density gained while the pressure stays below 5% of the yield stress A (stage 1), and the
    final pressure over A (stage 2).

    Plastic densification alone needs a sizeable fraction of the yield stress from the first
    contact on (a square lattice of perfectly plastic discs pressed by 0.02 in density has
    contacts a = 0.23 R wide carrying 1.5-3 A: P = 0.3-0.7 A), so density gained at nearly zero
    pressure is rearrangement.
    """
    ceiling = REARRANGEMENT_PRESSURE * TI64.law.yield_stress
    above = np.flatnonzero(pressure > ceiling)
    first = int(above[0]) if above.size else len(rho) - 1
    return {
        "pressure_ceiling_MPa": float(ceiling),
        "density_at_ceiling": float(rho[first]),
        "rearrangement_gain": float(rho[first] - rho[0]),
        "total_gain": float(rho[-1] - rho[0]),
        "final_pressure_to_yield_stress": float(pressure[-1] / TI64.law.yield_stress),
    }


def _at_levels(rho: np.ndarray, values: np.ndarray) -> dict[str, float | None]:
    """``values`` where the loading first reaches each of :data:`LEVELS` (None: never)."""
    return dict(zip(map(str, LEVELS), common.pressure_at(rho, values, LEVELS), strict=True))


def _thin(values: np.ndarray) -> list[float]:
    step = max(1, math.ceil(len(values) / CURVE_POINTS))
    return [float(v) for v in values[::step]] + ([float(values[-1])] if step > 1 else [])


def analyse(folder: Path, summary: dict) -> dict:
    """Derived numbers of one friction's run (see the module docstring)."""
    data = loading_rows(folder)
    rho, pressure, strain = data["relative_density"], data["pressure"], data["true_strain"]
    mass = summary["model"]["solid_area_mm2"] * TI64.density * G_CM3_TO_TONNE_MM3
    energy = energy_per_mass(data["external_work"], mass)
    quasi = common.quasi_static_start(folder)
    internal = np.maximum(data["internal_energy"], 1e-300)
    model = summary["model"]
    return {
        "initial_density": float(rho[0]),
        "initial_density_discs": model["disc_area_mm2"]
        / (model["die_width_mm"] * model["initial_height_mm"]),
        "final_density": float(rho[-1]),
        "final_true_strain": float(strain[-1]),
        "density_at_strain_024": float(np.interp(REPORTED_STRAIN, strain, rho)),
        "final_pressure_MPa": float(pressure[-1]),
        "pressure_at": _at_levels(rho, pressure),
        "energy_at": _at_levels(rho, energy),
        "final_energy_J_per_g": float(energy[-1]),
        "quasi_static_from": {"density": float(rho[quasi]), "pressure_MPa": float(pressure[quasi])},
        "two_stages": two_stages(rho, pressure),
        "max_kinetic_to_internal_quasi_static": float(
            np.max(data["kinetic_energy"][quasi:] / internal[quasi:])
        ),
        "max_kinetic_to_internal": summary["statistics"]["max_kinetic_to_internal"],
        "friction_to_work": float(data["friction_dissipation"][-1] / data["external_work"][-1]),
        "curve": {
            "true_strain": _thin(strain),
            "relative_density": _thin(rho),
            "pressure_MPa": _thin(pressure),
            "energy_J_per_g": _thin(energy),
        },
        "elements": model["elements"],
        "added_mass_fraction": summary["statistics"].get("added_mass_fraction"),
        "mass_scaling": summary["statistics"].get("mass_scaling"),
        "time_step_s": summary["statistics"].get("time_step_s"),
        "wall_time_s": summary["statistics"]["wall_time_s"],
        "steps": summary["statistics"]["steps"],
        "warnings": summary.get("warnings", []),
    }


def heckel_fit(data: dict[str, np.ndarray], density_min: float) -> FitResult:
    """Heckel fit of a run's loading rows (:func:`loading_rows`) from ``density_min`` on."""
    return fit_heckel(data["relative_density"], data["pressure"], rho_min=density_min, p_min=1.0)


def compare_frictions(out: Path, cases: dict[str, dict]) -> list[float]:
    """Fit every friction on the same density range and average its pressure there.

    The range starts where the last of the runs turns quasi-static (kinetic / internal energy
    <= 5% from there on) and ends at the final density (the same for every friction under
    displacement control): as the paper compares its models "in the same density range". Adds
    ``heckel`` and ``mean_pressure_MPa`` (the mean over density of P(rho) on the range) to each
    case; returns the range.
    """
    low = max(case["quasi_static_from"]["density"] for case in cases.values())
    high = min(case["final_density"] for case in cases.values())
    grid = np.linspace(low, high, 50)
    for name, case in cases.items():
        data = loading_rows(out / name)
        fit = heckel_fit(data, low)
        case["heckel"] = {
            "K_per_MPa": fit.parameter("K").value,
            "K_interval": [fit.parameter("K").lower, fit.parameter("K").upper],
            "A": fit.parameter("A").value,
            "R2": fit.r_squared,
            "points": fit.n_used,
        }
        pressure = np.interp(grid, data["relative_density"], data["pressure"])
        case["mean_pressure_MPa"] = float(pressure.mean())
    return [float(low), float(high)]


def mesh_area_ratio(fineness: float) -> float:
    """Meshed over exact disc area at ``fineness`` (the O-grid's boundary is a polygon)."""
    mesh = structured_unit_disc(*divisions_for_fineness(fineness))
    boundary = mesh.nodes[mesh.boundary]
    x, y = boundary[:, 0], boundary[:, 1]
    return float(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / math.pi)


def paper_size_packing() -> dict:
    """Initial density of the paper's packing (174 discs, die 2.0 mm, seed 1): no run."""
    packing = build_packing(FULL.discs, FULL.width, FULL.seed)
    rho_discs = packing.relative_density()
    rho_mesh = rho_discs * mesh_area_ratio(FULL.fineness)
    return {
        "discs": FULL.discs,
        "width_mm": FULL.width,
        "initial_height_mm": packing.die.height,
        "initial_density_discs": rho_discs,
        "initial_density_mesh": rho_mesh,
        "density_at_paper_strain": rho_mesh * math.exp(TRUE_STRAIN),
    }


def read_experiment(path: Path = EXPERIMENT) -> list[dict[str, float]]:
    """The paper's experiment table (Table 3): one dict of numbers per compact."""
    with path.open() as handle:
        lines = [line for line in handle if not line.startswith("#")]
    return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(lines)]


def main(argv: list[str] | None = None) -> dict:
    """Run the study; returns what it writes to ``OUT/results.json``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the small size the tests use")
    parser.add_argument("-o", "--output", required=True, help="output folder")
    parser.add_argument("--frictions", nargs="*", type=float, help="these frictions only")
    parser.add_argument("--fineness", type=float, help="override the size's mesh fineness")
    parser.add_argument("--true-strain", type=float, help="override the final true strain")
    parser.add_argument(
        "--solver",
        choices=("explicit", "default"),
        help="override the size's solver: the studies' explicit one (faceted contact) or the "
        "scene defaults (implicit backward Euler, smooth contact)",
    )
    common.add_jobs_option(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    size = QUICK if args.quick else FULL
    if args.fineness:
        size = replace(size, fineness=args.fineness)
    if args.frictions:
        size = replace(size, frictions=tuple(args.frictions))
    if args.true_strain:
        size = replace(size, true_strain=args.true_strain)
    if args.solver:
        size = replace(size, solver=args.solver)
    out = Path(args.output)
    packing = build_packing(size.discs, size.width, size.seed)
    results: dict = {"size": "quick" if args.quick else "full", "settings": asdict(size)}
    results["cases"] = {}
    cases = {
        f"mu_{friction:.2f}": (
            out / f"mu_{friction:.2f}",
            scene_for(size, friction, packing.die.height),
            packing,
        )
        for friction in size.frictions
    }
    start = time.perf_counter()
    summaries = common.run_cases(cases, args.jobs, progress=None if args.quiet else print)
    print(f"runs: {time.perf_counter() - start:.1f} s")
    for friction, name in zip(size.frictions, cases, strict=True):
        results["cases"][name] = {"friction": friction, **analyse(out / name, summaries[name])}
    results["heckel_density_range"] = compare_frictions(out, results["cases"])
    results["paper_size_packing"] = paper_size_packing()
    results["experiment"] = read_experiment()
    common.write_json(out / "results.json", results)
    return results


if __name__ == "__main__":
    main()
