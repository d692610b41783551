"""Rigid-disc DEM against MPFEM: where the DEM stops following the compaction of Cu discs.

Run: ``python benchmarks/bench_dem_vs_mpfem.py [packings] [-o FIGURE.png]`` (packings
comma-separated from ``tetragonal,random``; default both; figure default
``runs/bench_dem_vs_mpfem.png``).

The same packing is pressed twice: by MPFEM (Cu of cu-packings-2d: E = 120 GPa, nu = 0.3,
sigma_y = C (eps0 + ebar)^n, C = 448 MPa, n = 0.126; mu = 0.2 between particles and on the
punches, smooth die wall) and by the rigid-disc DEM of :mod:`mpfem.dem` (frictionless,
elastic-perfectly-plastic contacts with hardness H = 3 sigma_y, sigma_y the power law's flow
stress at Tabor's representative strain 0.08; punch increments of 1.25e-4 of the initial
height, the default of :func:`mpfem.dem.press`). Packings and MPFEM settings:

- ``tetragonal``: ``packings.tetragonal(n=16, diameter=2.0)``, implicit solver as in
  ``examples/cu_tetragonal16.toml`` (fineness 10, increments of at most 0.2 mm), pressed to
  rho = 0.96 (the example stops at 0.95) without release;
- ``random``: the 24-disc gravity deposit (seed 1), explicit F-bar solver with the QUICK
  settings of ``studies/cu_packings_2d/compute.py`` (fineness 6, 2000 mm/s, mass scaling to a
  6e-8 s step, to rho = 0.97); run twice, with mu = 0.2 and frictionless (mu = 0 everywhere),
  the latter the like-for-like partner of the frictionless DEM.

Both densities are the exact disc area over the die width times the punch height (MPFEM's
``relative_density_disc``), so equal densities mean equal punch heights. Printed: both rho-P
tables at rho = 0.70 ... 0.95, the density where the DEM punch pressure first departs from
MPFEM's by more than 20% (scanned in steps of 0.005 from the last MPFEM row below 5 MPa: the
explicit run's start-up transient and the first contacts are left out) and where the DEM's
overlap area first exceeds 5% of the disc area; also the first density within 20%, the next
departure after it, and the density from which on the DEM stays more than 20% off (the scan ends
at rho = 0.95). The DEM is run twice: with H = 3 sigma_y, and with H scaled to match MPFEM's
pressure at rho = 0.80 (P is proportional to H once every contact is plastic, so this tests the
shape of the curve, not the hardness).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
from charts import plot_dem_against_mpfem
from cu_scene import COPPER, cu_scene

import packings
from mpfem.compaction import run_compaction
from mpfem.dem import DemCompaction, PlasticDiscContact, press
from mpfem.results import MemoryRecorder
from packings.deposit import deposit
from packings.sizes import monodisperse

# (fineness, [loading], [solver]) of the MPFEM runs; the random one is the QUICK size of
# studies/cu_packings_2d/compute.py (copied, so that this script runs without the studies package)
MPFEM_RUNS = {
    "tetragonal": (
        10,
        {"target_density": 0.96, "punch_speed": 1.0, "unload": False},
        {"kind": "implicit", "max_increment": 0.2},
    ),
    "random": (
        6,
        {"target_density": 0.97, "punch_speed": 2000.0, "unload": False},
        {"kind": "explicit", "element": "fbar", "target_time_step": 6e-8},
    ),
}
LAW = COPPER.law  # the power law of cu-packings-2d (mpfem/data/materials.toml)
DIAMETER = 2.0  # mm
RANDOM_DISCS = 24
TABLE = np.round(np.arange(0.70, 0.951, 0.05), 2)
REPRESENTATIVE_STRAIN = 0.08  # Tabor: H ~ 3 sigma(0.08)
DEPARTURE = 0.20
OVERLAP_LIMIT = 0.05
SCAN_FROM_PRESSURE = 5.0  # MPa
CALIBRATION_DENSITY = 0.80
# MPFEM friction of each packing: the paper's 0.2; the random packing also frictionless, like
# the DEM, since its early densification is particle rearrangement
FRICTIONS = {"tetragonal": (0.2,), "random": (0.2, 0.0)}


def copper_flow_stress(strain: float) -> float:
    """Flow stress of the cu-packings-2d power law at equivalent plastic strain ``strain``, MPa."""
    c, n, e = LAW.strength_coefficient, LAW.hardening_exponent, LAW.youngs_modulus
    eps0 = (c / e) ** (1.0 / (1.0 - n))
    return c * (eps0 + strain) ** n


def mpfem_curve(kind: str, friction: float) -> tuple[np.ndarray, np.ndarray, float]:
    """MPFEM density (disc area / box) and punch pressure (MPa) of one packing, wall time (s).

    ``friction``: Coulomb coefficient between particles and on the punches (die wall smooth)."""
    fineness, loading, solver = MPFEM_RUNS["tetragonal" if kind == "tetragonal" else "random"]
    scene = cu_scene(fineness, loading, solver, friction=friction)
    packing = build_packing(kind)
    recorder = MemoryRecorder()
    start = time.perf_counter()
    run_compaction(scene, packing, recorder, progress=None)
    wall = time.perf_counter() - start
    return recorder.column("relative_density_disc"), recorder.column("punch_pressure_MPa"), wall


def build_packing(kind: str) -> packings.Packing:
    """The 16-disc tetragonal packing or the 24-disc gravity deposit (seed 1), d = 2 mm, Cu."""
    if kind == "tetragonal":
        return packings.tetragonal(n=16, diameter=DIAMETER, material="Cu")
    return deposit(
        monodisperse(RANDOM_DISCS, DIAMETER), materials=np.full(RANDOM_DISCS, "Cu"), seed=1
    )


def first_density(rho: np.ndarray, flag: np.ndarray) -> float | None:
    """The first density at which ``flag`` holds, or None."""
    hits = np.flatnonzero(flag)
    return float(rho[hits[0]]) if hits.size else None


def interpolate(rho: np.ndarray, values: np.ndarray, levels: np.ndarray) -> np.ndarray:
    """``values`` at ``levels`` on the loading branch (NaN outside the range reached)."""
    end = int(np.argmax(rho)) + 1
    order = np.argsort(rho[:end], kind="stable")
    r, v = rho[:end][order], values[:end][order]
    out = np.interp(levels, r, v)
    out[(levels < r[0]) | (levels > r[-1])] = np.nan
    return out


def report_thresholds(
    rho_fem: np.ndarray, p_fem: np.ndarray, dem: DemCompaction, name: str
) -> float | None:
    """Print (and return the first) density where the DEM departs from MPFEM by > DEPARTURE."""
    end = int(np.argmax(rho_fem)) + 1
    low = np.flatnonzero(p_fem[:end] < SCAN_FROM_PRESSURE)
    start_scan = rho_fem[low[-1] + 1] if low.size else rho_fem[0]
    top = min(rho_fem.max(), dem.relative_density.max(), TABLE[-1])
    grid = np.arange(np.ceil(start_scan / 0.005) * 0.005, top + 1e-9, 0.005)
    ratio = interpolate(dem.relative_density, dem.punch_pressure, grid) / interpolate(
        rho_fem, p_fem, grid
    )
    off = np.abs(ratio - 1.0) > DEPARTURE
    parted = first_density(grid, off)
    within = first_density(grid, ~off)
    print(f"  DEM ({name}): first > {DEPARTURE:.0%} from MPFEM at rho = {fmt(parted)}; first "
          f"within {DEPARTURE:.0%} at rho = {fmt(within)}", end="")  # fmt: skip
    if within is not None:
        later = first_density(grid[grid > within], off[grid > within])
        print(f"; departs again at rho = {fmt(later)}", end="")
        inside = np.flatnonzero(~off)
        for_good = float(grid[inside[-1] + 1]) if inside[-1] + 1 < grid.size else None
        print(f"; outside {DEPARTURE:.0%} for good from rho = {fmt(for_good)}", end="")
    print()
    return parted


def fmt(value: float | None) -> str:
    """A density for the report, 3 decimals, or 'never'."""
    return "never" if value is None else f"{value:.3f}"


def compare(kind: str, friction: float, law: PlasticDiscContact) -> dict:
    """Press one packing by MPFEM and by DEM (H = 3 sigma_y, and H fitted to MPFEM at
    CALIBRATION_DENSITY); print the tables and thresholds; return the curves."""
    rho_fem, p_fem, fem_wall = mpfem_curve(kind, friction)
    packing = build_packing(kind)
    start = time.perf_counter()
    dem = press(packing, law, target_density=0.96)
    dem_wall = time.perf_counter() - start
    scale = (
        interpolate(rho_fem, p_fem, np.array([CALIBRATION_DENSITY]))[0]
        / interpolate(dem.relative_density, dem.punch_pressure, np.array([CALIBRATION_DENSITY]))[0]
    )
    fitted_law = replace(law, hardness=scale * law.hardness)
    fitted = press(packing, fitted_law, target_density=0.96)
    print(f"\n{kind}, MPFEM with mu = {friction:g}: {packing.n_particles} discs, initial rho "
          f"{packing.relative_density():.4f}; MPFEM {fem_wall:.1f} s; DEM {dem_wall:.2f} s "
          f"({len(dem.iterations) - 1} increments, {dem.iterations.sum()} FIRE steps)")  # fmt: skip
    print(f"fitted DEM: H = {fitted_law.hardness:.2f} MPa ({scale:.4f} x 3 sigma_y), matching "
          f"MPFEM at rho = {CALIBRATION_DENSITY:.2f}")  # fmt: skip
    columns = [interpolate(rho_fem, p_fem, TABLE)] + [
        interpolate(d.relative_density, values, TABLE)
        for d in (dem, fitted)
        for values in (d.punch_pressure, d.overlap_fraction)
    ]
    print("rho    MPFEM P   DEM P (H=3sy)  ratio  overlap   DEM P (fitted H)  ratio  overlap")
    for rho, p_f, p_d, o_d, p_c, o_c in zip(TABLE, *columns, strict=True):
        ratio, ratio_fitted = (p / p_f if p_f > 0.0 else np.nan for p in (p_d, p_c))
        print(f"{rho:.2f}  {p_f:8.2f}  {p_d:13.2f}  {ratio:5.3f}  {o_d:7.4f}   {p_c:16.2f}  "
              f"{ratio_fitted:5.3f}  {o_c:7.4f}")  # fmt: skip
    print(f"pressures in MPa; overlap = DEM overlap area / disc area; scans in steps of 0.005 "
          f"from the last MPFEM row below {SCAN_FROM_PRESSURE:g} MPa")  # fmt: skip
    parted = report_thresholds(rho_fem, p_fem, dem, "H = 3 sigma_y")
    report_thresholds(rho_fem, p_fem, fitted, "fitted H")
    for name, d in (("H = 3 sigma_y", dem), ("fitted H", fitted)):
        overlapped = first_density(d.relative_density, d.overlap_fraction > OVERLAP_LIMIT)
        print(f"  DEM ({name}): overlap area first exceeds {OVERLAP_LIMIT:.0%} of the disc area at "
              f"rho = {fmt(overlapped)}")  # fmt: skip
    return {"mpfem": (rho_fem, p_fem), "dem": dem, "fitted": fitted, "parted": parted}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("packings", nargs="?", default="tetragonal,random")
    parser.add_argument("-o", "--output", default="runs/bench_dem_vs_mpfem.png")
    args = parser.parse_args()
    kinds = args.packings.split(",")
    unknown = sorted(set(kinds) - {"tetragonal", "random"})
    if unknown:
        parser.error(f"unknown packing(s) {', '.join(unknown)}: choose tetragonal, random")
    flow_stress = copper_flow_stress(REPRESENTATIVE_STRAIN)
    law = PlasticDiscContact.from_flow_stress(LAW.youngs_modulus, LAW.poisson_ratio, flow_stress)
    print(f"DEM law: sigma_y = {flow_stress:.2f} MPa at strain {REPRESENTATIVE_STRAIN}, "
          f"H = {law.hardness:.2f} MPa, k_pair = {law.pair_stiffness:.0f} MPa, k_wall = "
          f"{law.wall_stiffness:.0f} MPa; frictionless")  # fmt: skip
    cases = [(kind, mu) for kind in kinds for mu in FRICTIONS[kind]]
    results = {f"{kind}, MPFEM μ = {mu:g}": compare(kind, mu, law) for kind, mu in cases}
    curves = {
        kind: [
            (d.relative_density, d.punch_pressure, d.overlap_fraction, name)
            for d, name in ((r["dem"], "H = 3 σ_y"), (r["fitted"], "H fitted"))
        ]
        for kind, r in results.items()
    }
    mpfem = {kind: r["mpfem"] for kind, r in results.items()}
    plot_dem_against_mpfem(mpfem, curves, args.output, overlap_limit=OVERLAP_LIMIT)
    print(f"\nfigure: {args.output}")


if __name__ == "__main__":
    main()
